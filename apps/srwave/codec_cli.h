// Helpers shared by the codec commands (encode, decode, info, rd).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sr_input.h"
#include "srwave/mesh_codec.h"

namespace srwave::cli {

// What `encode` and `rd` share: the input, its remeshing and the coding options.
struct CodecArgs {
  std::string input, border = "pbsym", remesh = "auto", transform = "lifted";
  int clusters = 2, segment_level = -1, threads = 0;
  int quantization_bits = EncodeOptions{}.quantization_bits;
  int base_bits = EncodeOptions{}.base_position_bits;
  bool no_update = false;  // --transform butterfly
  int base_normal_bits = EncodeOptions{}.base_normal_bits;
  double tangent_weight = EncodeOptions{}.tangent_weight;
  int levels = 0;
  uint32_t base_vertices = 0;
  double base_max_error = 0;     // percent of the diagonal; 0: no bound
  std::string creases = "auto";  // parse_crease_angle
  ReadOptions read;
};
// Registers IN and the options of CodecArgs on `sub`.
void add_codec_options(CLI::App* sub, CodecArgs* a);

// The input as the codec takes it (an SR mesh as it is, else remeshed, as --remesh says) and
// the encoder options that `a` sets (the reference vertex count is the input's).
struct CodecInput {
  SrInput sr;
  EncodeOptions encode;
};
Result<CodecInput> load_codec_input(const CodecArgs& a);

// JSON null for NaN and infinities (JSON has no such numbers).
nlohmann::json finite_or_null(double x);

// "lifted butterfly" or "butterfly": the transform a file codes, as reports name it.
const char* transform_name(bool lifted);

// "global", "border" or "patch N".
std::string stream_name(uint32_t stream);

nlohmann::json stream_json(const StreamSummary& s);
nlohmann::json encoded_json(const EncodedMesh& e);

// Parses "ID:BYTES,ID:BYTES,*:BYTES" (BYTES a number or "all"; "*" sets the default for
// unlisted patches) into the decoder's per-patch budgets.
Result<Ok> parse_patch_budgets(const std::string& spec, DecodeOptions& options);

// `srwave info` of a .srw file.
int run_srw_info(const std::string& path, bool json);

}  // namespace srwave::cli
