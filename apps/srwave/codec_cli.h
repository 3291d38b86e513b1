// Helpers shared by the codec commands (encode, decode, info, rd).
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sr_input.h"
#include "srwave/mesh_codec.h"
#include "srwave/metrics.h"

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
  double base_max_error = -1;      // percent of the diagonal; 0: no bound; < 0: not given
  std::string creases = "auto";    // parse_crease_angle
  std::string base_search = "on";  // or "off" (the base search, sr_input.h)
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
// `searched`: the command codes under a byte budget or the whole stream (no PSNR target),
// where the base search applies.
Result<CodecInput> load_codec_input(const CodecArgs& a, bool searched);

// What encode_best coded: the file and each SR mesh tried.
struct BestEncoding {
  struct Trial {
    uint32_t base_vertices = 0;
    int levels = 0;
    uint32_t sr_vertices = 0;
    uint64_t bytes = 0;          // 0: not coded (refused says why)
    double psnr_input_db = NAN;  // of the encoder's reconstruction; NaN: not measured
    std::string refused;         // the encoder's message (say, the budget is below the fixed part)
    std::string unmeasured;      // why a coded file has no PSNR (the metric's message)
  };
  EncodedMesh encoded;
  std::vector<Trial> trials;  // one per SR mesh coded, in the order of SrInput::sr_meshes
  size_t chosen = 0;          // index into trials and into SrInput::sr_meshes
};
// Encodes the SR mesh of `in` with `o`. When `in` has more (the base search) and `o` has a
// byte budget or none (the whole stream; not a PSNR target, which is against each SR mesh),
// encodes each of them too and keeps the file whose reconstruction comes nearest the input: the
// larger PSNR of the symmetric surface distance with `metric`, which depends on the meshes, the
// sample count and the seed only, so the choice does not depend on the threads; a tie keeps the
// earlier. `input_index`: the input's SurfaceIndex, if the caller has it (else built here). An SR
// mesh whose fixed part exceeds the budget, or an alternative the encoder refuses, drops out
// (Trial::refused); when every one is over the budget, the error is that of the smallest base
// (taken as the smallest fixed part: the base mesh is most of it); any other error of the first SR
// mesh is returned as it is.
Result<BestEncoding> encode_best(const SrInput& in, EncodeOptions o, const DistanceOptions& metric,
                                 const SurfaceIndex* input_index = nullptr);
// The measure encode and rd choose with: kMinDefaultSamples area samples a direction, whatever
// the meshes' size (the SR meshes of docs/rd.md have 66 k - 3.4 M faces), so the search's cost
// stays that of a few codings. docs/metrics.md measured 200 000 samples within 0.2 % of the
// converged RMS on meshes of up to 75 k faces, and 0.5 samples a face within 1.6 % (0.14 dB);
// two files closer than that are about as good as each other.
DistanceOptions base_search_metric(int threads);
// The JSON of the trials ("base_search": one object per SR mesh tried, "chosen": true on one).
nlohmann::json trials_json(const BestEncoding& best);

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
