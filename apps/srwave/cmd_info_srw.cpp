// srwave info FILE.srw [--json]: header, levels, patches and their streams, the layers and the
// encoder's distortion estimate after each part, without decoding the coefficients.
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "codec_cli.h"
#include "commands.h"
#include "srwave/file_util.h"
#include "srwave/mesh_codec.h"

namespace srwave::cli {

int run_srw_info(const std::string& path, bool json) {
  auto file = read_file_bytes(path);
  if (!file) return report_error(file.error());
  auto summary = summarize_mesh_file(
      std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(file->data()), file->size()), path);
  if (!summary) return report_error(summary.error());
  const FileSummary& s = *summary;
  if (json) {
    nlohmann::json streams = nlohmann::json::array(), parts = nlohmann::json::array();
    for (const StreamSummary& st : s.streams) streams.push_back(stream_json(st));
    for (const FileSummary::Part& p : s.parts) {
      nlohmann::json j = {{"stream", stream_name(p.stream)},
                          {"layer", p.layer},
                          {"offset", p.offset},
                          {"bytes", p.bytes}};
      if (p.distortion >= 0) j["estimated_distortion"] = p.distortion;
      parts.push_back(j);
    }
    nlohmann::json j = {
        {"file", path},
        {"format_version", s.container_version},
        {"bytes", s.file_bytes},
        {"levels", s.levels},
        {"base_vertices", s.base_vertices},
        {"base_faces", s.base_faces},
        {"vertices", s.vertices},
        {"faces", s.faces},
        {"reference_vertices", s.reference_vertex_count},
        {"bits_per_reference_vertex",
         8.0 * double(s.file_bytes) / double(std::max(s.reference_vertex_count, 1u))},
        {"border_rule", border_rule_name(s.border)},
        {"segmentation_level", s.segmentation_level},
        {"patches", s.patch_count},
        {"clusters", s.clusters},
        {"step", s.step},
        {"level_weights", s.level_weights},
        {"tangent_weight", s.tangent_weight},
        {"base_position_bits", s.base_position_bits},
        {"base_normal_bits", s.base_normal_bits},
        {"transform", transform_name(s.lifted)},
        {"chunks",
         {{"header", s.header_bytes},
          {"base_mesh", s.base_bytes},
          {"segmentation", s.segmentation_bytes}}},
        {"streams", streams},
        {"parts", parts}};
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print(
      "file:         {} (srwave format version {}), {} bytes, {:.3f} bits per original "
      "vertex ({})\n",
      path, s.container_version, s.file_bytes,
      8.0 * double(s.file_bytes) / double(std::max(s.reference_vertex_count, 1u)),
      s.reference_vertex_count);
  fmt::print(
      "mesh:         {} levels over a base of {} vertices and {} faces: {} vertices, {} "
      "faces\n",
      s.levels, s.base_vertices, s.base_faces, s.vertices, s.faces);
  fmt::print(
      "chunks:       header {} B, base mesh {} B (Draco at {} bits{}), segmentation {} B\n",
      s.header_bytes, s.base_bytes, s.base_position_bits,
      s.base_normal_bits ? fmt::format(", normals refined by {} bits", s.base_normal_bits) : "",
      s.segmentation_bytes);
  fmt::print(
      "patches:      {} on level {} ({} clusters), border rule {}, step {:.4g}, tangent weight "
      "{:.4g}, {}\n",
      s.patch_count, s.segmentation_level, s.clusters, border_rule_name(s.border), s.step,
      s.tangent_weight, s.lifted ? "lifted Butterfly" : "Butterfly");
  fmt::print("{:<12} {:>8} {:>8} {:>10} {:>14} {:>14}\n", "stream", "cluster", "entries", "bytes",
             "initial dist.", "final dist.");
  for (const StreamSummary& st : s.streams)
    fmt::print("{:<12} {:>8} {:>8} {:>10} {:>14.4g} {:>14.4g}\n", stream_name(st.stream),
               st.cluster >= 0 ? std::to_string(st.cluster) : "-", st.entries, st.coded_bytes,
               st.initial_distortion, st.distortion);
  fmt::print("parts (truncation points, file order):\n");
  for (const FileSummary::Part& p : s.parts)
    fmt::print("  layer {:>2} {:<10} offset {:>9} bytes {:>8} estimated distortion after {}\n",
               p.layer, stream_name(p.stream), p.offset, p.bytes,
               p.distortion >= 0 ? fmt::format("{:.4g}", p.distortion) : "n/a");
  return kExitOk;
}

}  // namespace srwave::cli
