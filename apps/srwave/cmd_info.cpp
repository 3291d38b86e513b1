// srwave info MESH [--crease-angle DEG] [--json]: size, topology, bounding box, defects, creases
// and subdivision connectivity.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "codec_cli.h"
#include "commands.h"
#include "srwave/creases.h"
#include "srwave/file_util.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/topology.h"

namespace srwave::cli {
namespace {

struct InfoOptions {
  std::string input;
  double crease_angle = kAutoCreaseAngle;  // of the crease statistics
  ReadOptions read;
  bool json = false;
};

int run_info(const InfoOptions& o) {
  if (file_extension(o.input) == "srw") return run_srw_info(o.input, o.json);
  auto mesh = read_mesh(o.input, o.read);
  if (!mesh) return report_error(mesh.error());
  const TriMesh& m = *mesh;
  const TopologyReport t = analyze_topology(m.triangles, static_cast<uint32_t>(m.positions.size()));
  const BoundingBox box = bounding_box(m.positions);
  const FaceDefects defects = find_face_defects(m);
  // The creases the automatic --creases judges by (zeros on a non-manifold mesh).
  const CreaseStatistics creases = crease_statistics(m, o.crease_angle);
  const double automatic = automatic_crease_angle(
      o.crease_angle == kAutoCreaseAngle ? creases : crease_statistics(m, kAutoCreaseAngle));
  // Subdivision connectivity is only defined on a clean manifold mesh.
  std::string sr_status;
  Result<DetectedHierarchy> detected = make_error(ErrorCode::kNotSemiRegular, "");
  if (!t.manifold || defects.degenerate_faces > 0) {
    sr_status = "not checked (the mesh is not manifold)";
  } else {
    detected = detect_hierarchy(m, {}, o.input);
    if (!detected) sr_status = "none";
  }
  bool coarse_to_fine = false;
  if (detected) {
    coarse_to_fine = true;
    for (uint32_t v = 0; v < detected->input_vertex.size() && coarse_to_fine; ++v)
      coarse_to_fine = detected->input_vertex[v] == v;
  }
  if (o.json) {
    nlohmann::json j;
    j["file"] = o.input;
    j["vertices"] = m.positions.size();
    j["faces"] = m.triangles.size();
    j["edges"] = t.edges;
    j["components"] = t.components;
    j["boundary_loops"] = t.boundary_loops;
    j["boundary_edges"] = t.boundary_edges;
    j["genus"] = t.genus >= 0 ? nlohmann::json(t.genus) : nlohmann::json(nullptr);
    j["euler_characteristic"] = t.euler_characteristic;
    j["manifold"] = t.manifold;
    j["oriented"] = t.oriented;
    j["non_manifold_edges"] = t.non_manifold_edges;
    j["non_manifold_vertices"] = t.non_manifold_vertices;
    j["isolated_vertices"] = t.isolated_vertices;
    j["bounding_box"] = {{"min", {box.min.x, box.min.y, box.min.z}},
                         {"max", {box.max.x, box.max.y, box.max.z}},
                         {"diagonal", box.diagonal()}};
    j["defects"] = {{"degenerate_faces", defects.degenerate_faces},
                    {"duplicate_faces", defects.duplicate_faces},
                    {"zero_area_faces", defects.zero_area_faces},
                    {"unreferenced_vertices", defects.unreferenced_vertices}};
    j["creases"] = {{"angle_degrees", o.crease_angle},
                    {"edges", creases.edges},
                    {"ends", creases.ends},
                    {"corners", creases.corners},
                    {"automatic_angle_degrees", automatic}};
    nlohmann::json sr;
    sr["detected"] = detected.ok();
    if (detected) {
      const SrHierarchy& h = detected->hierarchy;
      sr["levels"] = h.levels();
      sr["base_vertices"] = h.base_vertex_count();
      sr["base_faces"] = h.base_triangles.size();
      sr["vertex_counts"] = h.vertex_count;
      sr["coarse_to_fine_order"] = coarse_to_fine;
    } else {
      sr["status"] = sr_status;
    }
    j["subdivision_connectivity"] = sr;
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("file:        {}\n", o.input);
  fmt::print("size:        {} vertices, {} faces, {} edges\n", m.positions.size(),
             m.triangles.size(), t.edges);
  fmt::print(
      "topology:    {} component(s), {} boundary loop(s), genus {}, {}manifold, {}oriented\n",
      t.components, t.boundary_loops, t.genus >= 0 ? std::to_string(t.genus) : "n/a",
      t.manifold ? "" : "NOT ", t.oriented ? "" : "NOT ");
  if (!t.manifold)
    fmt::print(
        "             {} non-manifold edge(s), {} non-manifold vertex(es), {} misoriented "
        "edge(s)\n",
        t.non_manifold_edges, t.non_manifold_vertices, t.misoriented_edges);
  fmt::print("bounding box: ({:.6g}, {:.6g}, {:.6g}) - ({:.6g}, {:.6g}, {:.6g}), diagonal {:.6g}\n",
             box.min.x, box.min.y, box.min.z, box.max.x, box.max.y, box.max.z, box.diagonal());
  fmt::print(
      "defects:     {} degenerate, {} duplicate, {} zero-area face(s), {} unreferenced "
      "vertex(es)\n",
      defects.degenerate_faces, defects.duplicate_faces, defects.zero_area_faces,
      defects.unreferenced_vertices);
  fmt::print(
      "creases:     {} edge(s) bending by more than {:g} degrees, {} end(s), {} corner(s): "
      "--creases auto takes {}\n",
      creases.edges, o.crease_angle, creases.ends, creases.corners,
      automatic > 0 ? fmt::format("{:g}", automatic) : std::string("none"));
  if (detected) {
    const SrHierarchy& h = detected->hierarchy;
    fmt::print("semi-regular: {} level(s) over a base mesh of {} vertices and {} faces{}\n",
               h.levels(), h.base_vertex_count(), h.base_triangles.size(),
               coarse_to_fine ? " (vertices listed coarse to fine)" : "");
  } else {
    fmt::print("semi-regular: {}\n", sr_status);
  }
  return kExitOk;
}

}  // namespace

void add_info_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* sub = app.add_subcommand(
      "info",
      "Size, topology, bounding box, defects and subdivision connectivity of a mesh; header, "
      "patches, streams and truncation points of a .srw file");
  sub->add_option("mesh", options->input, "Mesh file (OFF, OBJ, PLY, STL) or .srw file")
      ->required();
  sub->add_option("--crease-angle", options->crease_angle,
                  "the angle of the crease statistics, in degrees (the automatic --creases of "
                  "remesh and encode judges them at 45)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 179.999));
  add_read_flags(sub, options->read);
  sub->add_flag("--json", options->json, "Print JSON");
  commands.push_back({sub, [options] { return run_info(*options); }});
}

}  // namespace srwave::cli
