// Repairing a mesh into an oriented manifold (repair.h; ReadOptions::repair).
//
// Based on: A. Guéziec, G. Taubin, F. Lazarus, W. Horn, "Cutting and stitching: converting sets
// of polygons to manifold surfaces", IEEE TVCG 7(2), 2001, through CGAL's
// Polygon_mesh_processing::orient_polygon_soup (orientation by a walk over the faces across edges
// of two faces, a cut where two oriented faces disagree or an edge has more faces, then one copy
// of a vertex per extra fan of its faces).
#include "srwave/repair.h"

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/assertions.h>

#include <algorithm>
#include <array>
#include <numeric>
#include <vector>

#include "mesh/io_common.h"
#include "srwave/mesh_io.h"
#include "srwave/topology.h"

namespace srwave {
namespace {

std::string count(size_t n, const char* one, const char* many) {
  return fmt::format("{} {}", n, n == 1 ? one : many);
}

}  // namespace

std::string describe(const RepairReport& r) {
  if (!r.changed()) return "nothing changed";
  std::string out;
  if (r.removed_duplicate_faces > 0)
    out = count(r.removed_duplicate_faces, "duplicate face", "duplicate faces") + " removed";
  if (r.reoriented_faces > 0) {
    if (!out.empty()) out += ", ";
    out += count(r.reoriented_faces, "face", "faces") + " reoriented";
  }
  if (r.added_vertices > 0) {
    if (!out.empty()) out += ", ";
    out += fmt::format("{} split ({} added)", count(r.split_vertices, "vertex", "vertices"),
                       count(r.added_vertices, "vertex", "vertices"));
  }
  return out;
}

Result<RepairReport> repair_mesh(TriMesh& mesh, const std::string& name) {
  SRWAVE_TRY(check_mesh_arrays(mesh, name));  // also the vertex limit
  const size_t nv = mesh.positions.size();
  const auto vertex_count = static_cast<uint32_t>(nv);
  const TopologyReport before = analyze_topology(mesh.triangles, vertex_count);
  if (before.manifold && before.oriented) return RepairReport{};

  // The soup CGAL sees: the faces without a repeated corner (degenerate ones stay as they are,
  // outside the topology, as analyze_topology treats them), each once. A second face on the
  // same three vertices (in either orientation) would put three faces on each of its edges, and
  // CGAL would cut them all: a hole and two loose triangles. So it is removed; the first stays.
  const auto faces_in_file = static_cast<uint32_t>(mesh.triangles.size());
  std::vector<char> duplicate(faces_in_file, 0);
  {
    std::vector<std::pair<Tri, uint32_t>> sorted;  // corners ascending, face
    for (uint32_t f = 0; f < faces_in_file; ++f) {
      Tri t = mesh.triangles[f];
      std::sort(t.begin(), t.end());
      if (t[0] != t[1] && t[1] != t[2]) sorted.push_back({t, f});
    }
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 1; i < sorted.size(); ++i)
      if (sorted[i].first == sorted[i - 1].first) duplicate[sorted[i].second] = 1;
  }
  std::vector<uint32_t> kept;
  std::vector<std::array<size_t, 3>> soup;
  for (uint32_t f = 0; f < faces_in_file; ++f) {
    const Tri& t = mesh.triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0] || duplicate[f]) continue;
    kept.push_back(f);
    soup.push_back({t[0], t[1], t[2]});
  }
  // CGAL's "points" are only copied on a split (points.push_back(points[v])): with each
  // vertex's own index as its point, the appended entries name the input vertex they copy.
  std::vector<uint32_t> origin(nv);
  std::iota(origin.begin(), origin.end(), 0u);
  try {
    CGAL::Polygon_mesh_processing::orient_polygon_soup(origin, soup);
  } catch (const CGAL::Failure_exception& e) {  // a CGAL assertion in a debug build
    return make_error(ErrorCode::kNonManifold,
                      fmt::format("{}: cannot be repaired: {}", name, e.what()));
  }
  if (origin.size() > io_detail::kMaxVertices)
    return make_error(ErrorCode::kLimit,
                      fmt::format("{}: the repair needs {} vertices, above the limit of {}", name,
                                  origin.size(), io_detail::kMaxVertices));

  // Each kept face in its input corner order, with the copies CGAL put in, and whether CGAL
  // reversed it (found from the corners, so a rotation would not matter either).
  const size_t nk = kept.size();
  std::vector<Tri> faces(nk);
  std::vector<char> reversed(nk, 0);
  for (size_t i = 0; i < nk; ++i) {
    const Tri& t = mesh.triangles[kept[i]];
    const std::array<size_t, 3>& q = soup[i];
    std::array<uint32_t, 3> at{};  // position in q of each input corner
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        if (origin[q[k]] == t[j]) at[j] = k;
    for (int j = 0; j < 3; ++j) faces[i][j] = static_cast<uint32_t>(q[at[j]]);
    reversed[i] = (at[0] + 1) % 3 != at[1];
  }
  const auto repaired_vertices = static_cast<uint32_t>(origin.size());
  auto oriented = [&](size_t i) {
    const Tri& n = faces[i];
    return reversed[i] ? Tri{n[0], n[2], n[1]} : n;
  };
  std::vector<Tri> result(nk);
  for (size_t i = 0; i < nk; ++i) result[i] = oriented(i);
  const TopologyReport after = analyze_topology(result, repaired_vertices);
  if (!after.manifold || !after.oriented)
    return make_error(
        ErrorCode::kNonManifold,
        fmt::format("{}: cannot be repaired into an oriented manifold: {} misoriented edge(s), "
                    "{} non-manifold edge(s), {} non-manifold vertex(es) remain (a "
                    "non-orientable surface?)",
                    name, after.misoriented_edges, after.non_manifold_edges,
                    after.non_manifold_vertices));
  auto connectivity = build_connectivity(result, repaired_vertices, name);
  if (!connectivity) return connectivity.error();

  // CGAL keeps the orientation of each component's first face; the majority is kept instead,
  // so a closed surface with a few flipped faces keeps its outward side.
  size_t components = 0;
  const std::vector<uint32_t> component = face_regions(*connectivity, {}, &components);
  std::vector<size_t> faces_in(components, 0), reversed_in(components, 0);
  for (size_t i = 0; i < nk; ++i) {
    ++faces_in[component[i]];
    reversed_in[component[i]] += reversed[i];
  }
  RepairReport report;
  report.removed_duplicate_faces =
      static_cast<size_t>(std::count(duplicate.begin(), duplicate.end(), 1));
  for (size_t i = 0; i < nk; ++i) {
    if (2 * reversed_in[component[i]] > faces_in[component[i]]) reversed[i] = !reversed[i];
    report.reoriented_faces += reversed[i];
  }

  std::vector<char> split(nv, 0);
  for (size_t v = nv; v < origin.size(); ++v) {
    report.split_vertices += !split[origin[v]];
    split[origin[v]] = 1;
  }
  report.added_vertices = origin.size() - nv;
  mesh.positions.reserve(origin.size());
  for (size_t v = nv; v < origin.size(); ++v) mesh.positions.push_back(mesh.positions[origin[v]]);
  if (!mesh.colors.empty()) {
    mesh.colors.reserve(origin.size());
    for (size_t v = nv; v < origin.size(); ++v) mesh.colors.push_back(mesh.colors[origin[v]]);
  }
  for (size_t i = 0; i < nk; ++i) mesh.triangles[kept[i]] = oriented(i);
  if (report.removed_duplicate_faces > 0) {
    uint32_t out = 0;
    for (uint32_t f = 0; f < faces_in_file; ++f)
      if (!duplicate[f]) mesh.triangles[out++] = mesh.triangles[f];
    mesh.triangles.resize(out);
  }
  return report;
}

}  // namespace srwave
