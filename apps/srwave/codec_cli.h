// Helpers shared by the codec commands (encode, decode, info, rd).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "srwave/mesh_codec.h"

namespace srwave::cli {

// JSON null for NaN and infinities (JSON has no such numbers).
nlohmann::json finite_or_null(double x);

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
