// Helpers shared by the codec commands (codec_cli.h).
#include "codec_cli.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>

namespace srwave::cli {

nlohmann::json finite_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

std::string stream_name(uint32_t stream) {
  if (stream == kGlobalStream) return "global";
  if (stream == kBorderStream) return "border";
  return fmt::format("patch {}", stream);
}

nlohmann::json stream_json(const StreamSummary& s) {
  nlohmann::json j = {{"stream", stream_name(s.stream)},
                      {"entries", s.entries},
                      {"coded_bytes", s.coded_bytes},
                      {"initial_distortion", s.initial_distortion},
                      {"distortion", s.distortion}};
  if (s.stream < kBorderStream) j["patch"] = s.stream;
  if (s.cluster >= 0) j["cluster"] = s.cluster;
  if (s.full_bytes) j["full_bytes"] = s.full_bytes;
  return j;
}

nlohmann::json encoded_json(const EncodedMesh& e) {
  nlohmann::json streams = nlohmann::json::array();
  for (const StreamSummary& s : e.streams) streams.push_back(stream_json(s));
  return {{"bytes", e.file.size()},
          {"levels", e.hierarchy.levels()},
          {"base_vertices", e.hierarchy.base_vertex_count()},
          {"sr_vertices", e.hierarchy.total_vertex_count()},
          {"patches", e.patch_count},
          {"segmentation_level", e.segmentation_level},
          {"step", e.step},
          {"level_weights", e.level_weights},
          {"layers", e.layers},
          {"estimated_distortion", e.estimated_distortion},
          {"parts",
           {{"header", e.header_bytes},
            {"base_mesh", e.base_bytes},
            {"segmentation", e.segmentation_bytes},
            {"coefficients", e.coefficient_bytes},
            {"container", e.container_bytes}}},
          {"streams", streams},
          {"seconds",
           {{"base", e.seconds.base},
            {"segment", e.seconds.segment},
            {"analyze", e.seconds.analyze},
            {"entropy", e.seconds.entropy},
            {"allocate", e.seconds.allocate},
            {"encode_total", e.seconds.total}}}};
}

Result<Ok> parse_patch_budgets(const std::string& spec, DecodeOptions& options) {
  auto bad = [&](const std::string& item) {
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("--patches: expected ID:BYTES items (BYTES a number or 'all', "
                                  "ID a patch number or '*'), got '{}'",
                                  item));
  };
  std::stringstream in(spec);
  std::string item;
  while (std::getline(in, item, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == item.size()) return bad(item);
    const std::string id = item.substr(0, colon), value = item.substr(colon + 1);
    uint64_t bytes = UINT64_MAX;
    if (value != "all") {
      size_t used = 0;
      try {
        bytes = std::stoull(value, &used);
      } catch (...) {
        return bad(item);
      }
      if (used != value.size()) return bad(item);
    }
    if (id == "*") {
      options.default_patch_bytes = bytes;
      continue;
    }
    size_t used = 0;
    unsigned long patch = 0;
    try {
      patch = std::stoul(id, &used);
    } catch (...) {
      return bad(item);
    }
    if (used != id.size() || patch >= (1ul << 31)) return bad(item);
    options.patch_bytes.push_back({static_cast<uint32_t>(patch), bytes});
  }
  return Ok{};
}

}  // namespace srwave::cli
