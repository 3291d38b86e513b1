// libFuzzer target: the mesh decoder (decode_mesh, ProgressiveDecoder, summarize_mesh_file) on
// arbitrary bytes. The corpus holds tests/data/golden/mesh_v2.srw. Must return a mesh or an
// error, never crash, hang or read out of bounds (run with ASan/UBSan); max_faces is small to
// keep iterations fast.
//
// Each input is decoded twice:
//   1. as a whole file (most mutations stop at a CRC, which is what a damaged download meets);
//   2. as an edit of the golden file re-sealed with valid CRCs, so the payload parsers behind
//      them (codec header, Draco base mesh, segmentation, coefficient streams, distortion table)
//      see hostile bytes too. data[0] picks the chunk, data[1] the edit (replace the payload,
//      overwrite it from an offset, cut it, drop the chunk, or duplicate it), the rest is the
//      new bytes.
// Both decodes also run with a prefix, per-patch budgets and midpoint prediction picked from the
// input's last bytes, with decode_mesh and with a ProgressiveDecoder.
#include <cstdint>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include "srwave/container.h"
#include "srwave/mesh_codec.h"

namespace {

std::span<const uint8_t> bytes_of(const std::string& s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

// The golden file's chunks (empty if it cannot be read: mode 2 is then skipped).
const std::vector<srwave::Chunk>& golden_chunks() {
  static const std::vector<srwave::Chunk> chunks = [] {
    std::vector<srwave::Chunk> out;
    std::ifstream in(SRWAVE_FUZZ_GOLDEN, std::ios::binary);
    const std::string file{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    auto view = srwave::read_container(bytes_of(file), "golden");
    if (!view) return out;
    for (const srwave::ChunkView& c : view->chunks)
      out.push_back({c.type, c.part, c.stream, {c.bytes.begin(), c.bytes.end()}});
    return out;
  }();
  return chunks;
}

void decode(std::span<const uint8_t> file, std::span<const uint8_t> input) {
  srwave::DecodeOptions o;
  o.max_faces = uint64_t{1} << 16;
  o.threads = 1;
  (void)srwave::decode_mesh(file, o, "fuzz");
  (void)srwave::summarize_mesh_file(file, "fuzz");
  if (input.size() < 4 || file.empty()) return;
  // A prefix, a budget for one patch and for the others, and the prediction of empty patches.
  const uint8_t* t = input.data() + input.size() - 4;
  o.max_bytes = file.size() * t[0] / 255;
  o.patch_bytes.push_back({t[1] % 8u, uint64_t{t[2]} * 4});
  o.default_patch_bytes = t[3] & 1 ? UINT64_MAX : uint64_t{t[3]};
  o.undecoded =
      t[3] & 2 ? srwave::UndecodedPrediction::kMidpoint : srwave::UndecodedPrediction::kButterfly;
  (void)srwave::decode_mesh(file, o, "fuzz");
  // The progressive decoder: opened on the whole input, then the same prefix and budgets.
  auto progressive = srwave::ProgressiveDecoder::open(file, o, "fuzz");
  if (progressive) (void)progressive->decode(file, o);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const uint8_t> input(data, size);
  decode(input, input);

  std::vector<srwave::Chunk> chunks = golden_chunks();
  if (chunks.empty() || size < 2) return 0;
  const size_t k = data[0] % chunks.size();
  const std::span<const uint8_t> rest = input.subspan(2);
  std::vector<uint8_t>& payload = chunks[k].payload;
  switch (data[1] % 5) {
    case 0:  // replace
      payload.assign(rest.begin(), rest.end());
      break;
    case 1: {  // overwrite from an offset (the first byte of the rest, scaled)
      if (rest.empty() || payload.empty()) break;
      size_t at = payload.size() * rest[0] / 256;
      for (size_t i = 1; i < rest.size() && at < payload.size(); ++i, ++at) payload[at] = rest[i];
      break;
    }
    case 2:  // cut
      payload.resize(rest.empty() ? 0 : payload.size() * rest[0] / 256);
      break;
    case 3:  // drop the chunk
      chunks.erase(chunks.begin() + static_cast<std::ptrdiff_t>(k));
      break;
    default:  // duplicate it (a repeated part, an extra header...)
      chunks.insert(chunks.begin() + static_cast<std::ptrdiff_t>(k), chunks[k]);
      break;
  }
  auto file = srwave::write_container(chunks);
  if (file) decode(bytes_of(*file), input);
  return 0;
}
