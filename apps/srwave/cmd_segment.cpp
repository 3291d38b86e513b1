// srwave segment SR_MESH -o SEG.ply [--level c] [--clusters k] [--color patch|cluster|roughness]
//                [--min-patch-faces N] [--face-interiors] [--creases auto|off|DEG] [--json]
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "sr_input.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh_io.h"
#include "srwave/segment.h"
#include "srwave/wavelet.h"

namespace srwave::cli {
namespace {

struct SegmentCliOptions {
  std::string input, output;
  SegmentOptions segment;
  std::string creases = "off";  // parse_crease_angle: patches between creases instead
  std::string color = "patch";
  bool json = false;
};

Rgb8 rgb(double r, double g, double b) {
  auto c = [](double x) {
    return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0, 1.0) * 255));
  };
  return {c(r), c(g), c(b)};
}

Rgb8 hsv(double h, double s, double v) {
  h = (h - std::floor(h)) * 6.0;
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f),
               t = v * (1 - s * (1 - f));
  switch (i) {
    case 0:
      return rgb(v, t, p);
    case 1:
      return rgb(q, v, p);
    case 2:
      return rgb(p, v, t);
    case 3:
      return rgb(p, q, v);
    case 4:
      return rgb(t, p, v);
    default:
      return rgb(v, p, q);
  }
}

// Distinct colours for patch ids: hues stepped by the golden ratio never repeat and stay apart.
Rgb8 patch_color(uint32_t id) {
  return hsv(0.13 + 0.6180339887 * id, id % 2 ? 0.55 : 0.85, id % 3 == 1 ? 0.8 : 0.95);
}

// The paper's cluster colours: smooth dark blue, rough light green; more clusters get hues.
Rgb8 cluster_color(uint8_t cluster) {
  if (cluster == 0) return {20, 40, 150};
  if (cluster == 1) return {130, 230, 110};
  return patch_color(cluster + 7u);
}

// Blue -> cyan -> green -> yellow -> red, as the roughness scale of the paper's Fig. 6d / 10a.
Rgb8 roughness_color(double x) {
  x = std::clamp(x, 0.0, 1.0) * 4.0;
  if (x < 1) return rgb(0, x, 1);
  if (x < 2) return rgb(0, 1, 2 - x);
  if (x < 3) return rgb(x - 2, 1, 0);
  return rgb(1, 4 - x, 0);
}

int run_segment(const SegmentCliOptions& o) {
  auto mesh = read_mesh(o.input);
  if (!mesh) return report_error(mesh.error());
  auto detected = detect_hierarchy(*mesh, {}, o.input);
  if (!detected) return report_error(detected.error());
  const SrHierarchy& h = detected->hierarchy;
  std::vector<Vec3d> positions(h.total_vertex_count());
  for (uint32_t v = 0; v < positions.size(); ++v)
    positions[v] = mesh->positions[detected->input_vertex[v]];
  auto angle = parse_crease_angle(o.creases);
  if (!angle) return report_error(angle.error());
  const double creases = *angle < 0 ? automatic_crease_angle(h, positions) : *angle;
  auto seg = [&] {
    if (creases > 0) return segment_by_creases(h, positions, creases);
    std::vector<Vec3d> data = positions;
    analyze(h, build_stencils(h, Predictor::kButterfly), data);
    return segment(h, data, o.segment);
  }();
  if (!seg) {
    Error e = seg.error();
    e.message = o.input + ": " + e.message;
    return report_error(e);
  }
  const Segmentation& s = *seg;
  const int finest = h.levels();
  const std::vector<uint32_t> fine_patch = project_face_labels(h, s.level, s.face_patch, finest);

  // Labels are per face but colours per vertex: a finest vertex takes the label of its first
  // face (lowest index), so a patch border shows in the colour of the lower-numbered face's side.
  TriMesh out = finest_mesh(h, positions);
  std::vector<uint32_t> vertex_patch(out.positions.size(), kNoIndex);
  for (size_t f = 0; f < out.triangles.size(); ++f)
    for (uint32_t v : out.triangles[f])
      if (vertex_patch[v] == kNoIndex) vertex_patch[v] = fine_patch[f];
  out.colors.resize(out.positions.size());
  if (o.color == "roughness") {
    // Roughness lives on the vertices of level c; finer vertices interpolate linearly along the
    // hierarchy (midpoint of their parent edge), i.e. barycentrically inside each level-c face.
    std::vector<double> r(out.positions.size(), 0.0);
    std::copy(s.vertex_roughness.begin(), s.vertex_roughness.end(), r.begin());  // none: creases
    for (uint32_t v = h.vertex_count[s.level]; v < r.size(); ++v) {
      const auto& [a, b] = h.parent(v);
      r[v] = 0.5 * (r[a] + r[b]);
    }
    for (size_t v = 0; v < r.size(); ++v) out.colors[v] = roughness_color(r[v]);
  } else {
    for (size_t v = 0; v < out.colors.size(); ++v) {
      const uint32_t p = vertex_patch[v];
      out.colors[v] = o.color == "cluster" ? cluster_color(s.patch_cluster[p]) : patch_color(p);
    }
  }
  if (auto w = write_mesh(o.output, out); !w) return report_error(w.error());

  std::vector<size_t> faces(s.patch_count(), 0);
  for (uint32_t p : s.face_patch) ++faces[p];
  const size_t fine_per_coarse = size_t{1} << (2 * (finest - s.level));
  if (o.json) {
    nlohmann::json j;
    j["input"] = o.input;
    j["output"] = o.output;
    j["levels"] = finest;
    j["level"] = s.level;
    j["clusters"] = s.clusters;
    j["color"] = o.color;
    j["min_patch_faces"] = o.segment.min_patch_faces;
    if (creases > 0) {
      // The figures the automatic choice judges by (include/srwave/segment.h).
      std::vector<std::array<uint32_t, 2>> edges;
      auto crease = crease_base_edges(h, positions, creases, &edges);
      std::vector<uint32_t> degree(h.base_vertex_count(), 0);
      size_t count = 0;
      for (size_t e = 0; crease && e < edges.size(); ++e)
        if ((*crease)[e]) ++count, ++degree[edges[e][0]], ++degree[edges[e][1]];
      j["creases"] = creases;
      j["crease_base_edges"] = count;
      j["crease_ends"] = std::count(degree.begin(), degree.end(), 1u);
    }
    j["face_interiors"] = o.segment.include_face_interiors;
    j["level_faces"] = s.face_patch.size();
    j["finest_faces"] = out.triangles.size();
    j["cluster_centres"] = s.cluster_centres;
    j["clamp"] = {s.clamp_low, s.clamp_high};
    std::vector<size_t> cluster_vertices(s.clusters, 0);
    for (uint8_t c : s.vertex_cluster) ++cluster_vertices[c];
    j["cluster_vertices"] = cluster_vertices;
    j["patches"] = nlohmann::json::array();
    for (uint32_t p = 0; p < s.patch_count(); ++p)
      j["patches"].push_back({{"id", p},
                              {"cluster", s.patch_cluster[p]},
                              {"faces", faces[p]},
                              {"finest_faces", faces[p] * fine_per_coarse},
                              {"mean_roughness", s.patch_roughness[p]}});
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("{}: level {} of {} ({} faces), {} clusters, {} patches\n", o.input, s.level, finest,
             s.face_patch.size(), s.clusters, s.patch_count());
  fmt::print("{:>5} {:>7} {:>10} {:>12} {:>10}\n", "patch", "cluster", "faces", "finest faces",
             "roughness");
  for (uint32_t p = 0; p < s.patch_count(); ++p)
    fmt::print("{:>5} {:>7} {:>10} {:>12} {:>10.3f}\n", p, s.patch_cluster[p], faces[p],
               faces[p] * fine_per_coarse, s.patch_roughness[p]);
  fmt::print("wrote {} (coloured by {})\n", o.output, o.color);
  return kExitOk;
}

}  // namespace

void add_segment_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<SegmentCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "segment",
      "Cut an SR mesh into patches of different roughness from its wavelet coefficients");
  sub->add_option("mesh", options->input, "SR mesh (subdivision connectivity, any vertex order)")
      ->required();
  sub->add_option("-o,--output", options->output, "Coloured finest mesh to write (.ply or .obj)")
      ->required();
  auto* level = sub->add_option("--level", options->segment.level,
                                "Coarse level to segment (default: max(J - 3, 0), three finer "
                                "levels)")
                    ->check(CLI::NonNegativeNumber);
  auto* clusters =
      sub->add_option("--clusters", options->segment.clusters, "K-means clusters (0 = smoothest)")
          ->check(CLI::Range(1, kMaxClusters))
          ->capture_default_str();
  auto* min_faces =
      sub->add_option("--min-patch-faces", options->segment.min_patch_faces,
                      "Smaller patches (faces of the coarse level) merge into a neighbour")
          ->capture_default_str();
  auto* interiors =
      sub->add_flag("--face-interiors", options->segment.include_face_interiors,
                    "Also average the coefficients inside each coarse face into its three edges");
  sub->add_option("--creases", options->creases,
                  "DEG: patches between creases instead, base edges whose finest edges bend by "
                  "more than DEG degrees bound them (level 0, one cluster); auto: as srwave "
                  "encode decides (45 where the crease base edges form long chains, else off)")
      ->capture_default_str()
      ->check(crease_angle_validator())
      ->excludes(level)
      ->excludes(clusters)
      ->excludes(min_faces)
      ->excludes(interiors);
  sub->add_option("--color", options->color, "Vertex colours of the output")
      ->check(CLI::IsMember({"patch", "cluster", "roughness"}))
      ->capture_default_str();
  sub->add_flag("--json", options->json, "Print JSON");
  commands.push_back({sub, [options] { return run_segment(*options); }});
}

}  // namespace srwave::cli
