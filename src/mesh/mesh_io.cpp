// Mesh readers and writers.
//
// Why hand-written readers rather than CGAL's IO (CGAL::IO::read_polygon_soup / read_PLY):
// measured on a 500k-face binary PLY, CGAL reads in 0.15-0.2 s, which is fast enough, but it
// reports every failure as a bare `false` (a truncated PLY, a "nan" coordinate, an index out
// of range and a garbage file are indistinguishable), and gives no file position to cite.
// srwave promises one-line messages naming the problem, and needs the header counts checked
// against the file size before anything is allocated, so it needs its own header parsing
// anyway; the readers below work from the whole file in memory, never read past its end, and
// read the same 500k-face PLY in ~15 ms (bench/bench_mesh_io.cpp). OBJ, OFF and STL are small text
// / fixed-record formats where the same argument holds (tinyobjloader would add a dependency to the
// bottom module for ~100 lines, and triangulates polygons silently, which we must reject).
#include "srwave/mesh_io.h"

#include "mesh/io_common.h"
#include "srwave/file_util.h"

namespace srwave {
using namespace io_detail;
namespace {

// ---------------------------------------------------------------------------------------------
// Writers

template <class T>
void put(char*& p, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  std::memcpy(p, b, sizeof(T));
  p += sizeof(T);
}

std::string ply_bytes(const TriMesh& mesh, PlyEncoding encoding, bool colors) {
  std::string out = fmt::format(
      "ply\nformat {} 1.0\ncomment written by srwave\nelement vertex {}\nproperty double x\n"
      "property double y\nproperty double z\n{}element face {}\n"
      "property list uchar uint vertex_indices\nend_header\n",
      encoding == PlyEncoding::kAscii ? "ascii" : "binary_little_endian", mesh.vertex_count(),
      colors ? "property uchar red\nproperty uchar green\nproperty uchar blue\n" : "",
      mesh.face_count());
  if (encoding == PlyEncoding::kAscii) {
    auto it = std::back_inserter(out);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const Vec3d& p = mesh.positions[i];
      fmt::format_to(it, "{:.17g} {:.17g} {:.17g}", p.x, p.y, p.z);
      if (colors) {
        const Rgb8& c = mesh.colors[i];
        fmt::format_to(it, " {} {} {}", c.r, c.g, c.b);
      }
      out += '\n';
    }
    for (const Tri& t : mesh.triangles) fmt::format_to(it, "3 {} {} {}\n", t[0], t[1], t[2]);
    return out;
  }
  const size_t header = out.size();
  out.resize(header + mesh.vertex_count() * (24 + (colors ? 3 : 0)) + mesh.face_count() * 13);
  char* p = out.data() + header;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    put(p, mesh.positions[i].x);
    put(p, mesh.positions[i].y);
    put(p, mesh.positions[i].z);
    if (colors) {
      put(p, mesh.colors[i].r);
      put(p, mesh.colors[i].g);
      put(p, mesh.colors[i].b);
    }
  }
  for (const Tri& t : mesh.triangles) {
    put(p, uint8_t{3});
    for (uint32_t v : t) put(p, v);
  }
  return out;
}

std::string obj_bytes(const TriMesh& mesh, bool colors) {
  std::string out = "# written by srwave\n";
  auto it = std::back_inserter(out);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3d& p = mesh.positions[i];
    fmt::format_to(it, "v {:.17g} {:.17g} {:.17g}", p.x, p.y, p.z);
    if (colors) {
      // Six digits are plenty: the reader rounds back to the same byte.
      const Rgb8& c = mesh.colors[i];
      fmt::format_to(it, " {:.6g} {:.6g} {:.6g}", c.r / 255.0, c.g / 255.0, c.b / 255.0);
    }
    out += '\n';
  }
  for (const Tri& t : mesh.triangles) {
    fmt::format_to(it, "f {} {} {}\n", uint64_t{t[0]} + 1, uint64_t{t[1]} + 1, uint64_t{t[2]} + 1);
  }
  return out;
}

}  // namespace

Result<TriMesh> read_mesh(const std::string& path, const ReadOptions& options) {
  const std::string ext = file_extension(path);
  Result<TriMesh> (*reader)(const std::string&, std::string_view, const ReadOptions&) = nullptr;
  if (ext == "ply") reader = read_ply;
  if (ext == "off") reader = read_off;
  if (ext == "obj") reader = read_obj;
  if (ext == "stl") reader = read_stl;
  if (reader == nullptr) {
    return fail(path, ErrorCode::kUnsupported,
                ext.empty() ? std::string("no file extension (expected .off, .obj, .ply or .stl)")
                            : fmt::format("unknown mesh format '.{}' (expected .off, .obj, .ply or "
                                          ".stl)",
                                          ext));
  }
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  if (bytes->empty()) return fail(path, ErrorCode::kParse, "empty file");
  auto mesh = reader(path, std::string_view(bytes->data(), bytes->size()), options);
  if (!mesh || !options.repair) return mesh;
  auto report = repair_mesh(*mesh, path);
  if (!report) return report.error();
  if (options.on_repair) options.on_repair(path, *report);
  return mesh;
}

Status write_mesh(const std::string& path, const TriMesh& mesh, const WriteOptions& options) {
  const std::string ext = file_extension(path);
  if (ext != "ply" && ext != "obj") {
    return fail(path, ErrorCode::kUnsupported,
                fmt::format("cannot write format '.{}' (use .ply or .obj)", ext));
  }
  SRWAVE_TRY(check_mesh_arrays(mesh, path));
  const bool colors = options.write_colors && !mesh.colors.empty();
  const std::string bytes =
      ext == "ply" ? ply_bytes(mesh, options.ply_encoding, colors) : obj_bytes(mesh, colors);
  return write_file_atomically(path, bytes);
}

Status check_mesh_arrays(const TriMesh& mesh, const std::string& name) {
  const std::string& path = name;
  const size_t nv = mesh.positions.size();
  if (nv > kMaxVertices) {
    return fail(path, ErrorCode::kLimit,
                fmt::format("{} vertices, above the limit of {}", nv, kMaxVertices));
  }
  if (mesh.triangles.size() > kMaxFaces) {
    return fail(path, ErrorCode::kLimit,
                fmt::format("{} faces, above the limit of {}", mesh.triangles.size(), kMaxFaces));
  }
  if (!mesh.colors.empty() && mesh.colors.size() != nv) {
    return fail(path, ErrorCode::kInvalidMesh,
                fmt::format("{} colours for {} vertices", mesh.colors.size(), nv));
  }
  for (size_t i = 0; i < nv; ++i) {
    const Vec3d& p = mesh.positions[i];
    if (!is_finite(p)) {
      return fail(path, ErrorCode::kInvalidMesh,
                  fmt::format("non-finite coordinate at vertex {} ({}, {}, {})", i, p.x, p.y, p.z));
    }
  }
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (uint32_t v : mesh.triangles[f]) {
      if (v >= nv) return index_out_of_range(path, f, v, nv);
    }
  }
  return Ok{};
}

FaceDefects find_face_defects(const TriMesh& mesh) {
  FaceDefects d;
  const size_t nv = mesh.positions.size();
  const double diag = bounding_box(mesh.positions).diagonal();
  const double area_eps = 1e-12 * diag * diag;
  std::vector<char> referenced(nv, 0);
  std::vector<Tri> keys;
  keys.reserve(mesh.triangles.size());
  for (const Tri& t : mesh.triangles) {
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;  // check_mesh_arrays reports these
    for (uint32_t v : t) referenced[v] = 1;
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      // Counted only as degenerate: it has no area or orientation to compare.
      ++d.degenerate_faces;
      continue;
    }
    const Vec3d& a = mesh.positions[t[0]];
    const double n =
        norm(cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a));  // twice the area
    if (n == 0 || n < area_eps) ++d.zero_area_faces;
    Tri k = t;
    std::sort(k.begin(), k.end());  // any rotation or orientation gives the same key
    keys.push_back(k);
  }
  std::sort(keys.begin(), keys.end());
  d.duplicate_faces =
      keys.size() - static_cast<size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
  d.unreferenced_vertices =
      static_cast<size_t>(std::count(referenced.begin(), referenced.end(), 0));
  return d;
}

}  // namespace srwave