// Format constants of every file srwave writes, in one place. docs/format.md is the normative
// description; tests/data/golden holds a file of every released version, decoded forever.
#pragma once

#include <cstdint>

namespace srwave::format {

// Wavelet coefficient file (`srwave analyze`): base mesh + all coefficients, uncompressed.
inline constexpr char kCoefficientMagic[4] = {'S', 'R', 'W', 'C'};
// Version 1: base mesh + coefficients. Version 2 (current): adds a flags byte (offset 7) and an
// optional patch section (segmentation level, face labels, clusters, border rule).
inline constexpr uint16_t kCoefficientVersion = 2;
inline constexpr uint16_t kCoefficientOldestVersion = 1;
inline constexpr uint8_t kCoefficientFlagPatches = 1;
inline constexpr uint32_t kCoefficientHeaderBytes = 28;  // including the header's CRC-32C

// Bit-plane coefficient stream (include/srwave/codec.h, docs/codec.md): the arithmetic-coded
// body of a patch or level chunk of a .srw file. Its header is, per level present in the stream
// (ascending), the number of bit planes of that level in kBitplaneHeaderBits equiprobable bits.
inline constexpr int kBitplaneHeaderBits = 5;
inline constexpr int kBitplaneMaxPlanes = 30;          // quantised magnitudes < 2^30
inline constexpr int kArithmeticProbabilityBits = 16;  // model probabilities of a 0 bit
inline constexpr int kArithmeticMaxAdaptShift = 7;     // steady-state adaptation rate 2^-7

// Chunked container of a compressed mesh (.srw, include/srwave/container.h): a header, a chunk
// index a server can slice without decoding, then the chunk payloads in index order.
inline constexpr char kContainerMagic[4] = {'S', 'R', 'W', 'V'};
// Version 1: chunk types 1 to 4 (no codec payloads defined yet). Version 2: the codec payloads
// of docs/format.md and chunk type 5 (distortion table). Version 3: the same container; the
// codec header adds the tangent weight (f32 at offset 32), in [kMinTangentWeight, 1], and the
// coefficient streams the tangential pair decision. Version 4: the same layout; the
// coefficient streams take contexts from same-level neighbours too (docs/codec.md). Version 5:
// the same layout; the streams code quiet groups of entries (docs/codec.md). Version 6: the
// codec header adds the base mesh's normal refinement (u8 bits, at most
// kMaxBaseNormalBits, and f32 step, after the tangent weight), and with bits > 0 the base mesh
// chunk is u32 Draco length, Draco, the refinement. Version 7: the codec header adds the
// transform (u8: 0 plain, 1 lifted Butterfly), lifted only with one stream. Version 8 (current):
// the same layout; a lifted file may have several streams, each odd vertex updating only the
// ends of its edge in its own stream (docs/format.md).
inline constexpr uint16_t kContainerVersion = 8;
inline constexpr uint16_t kContainerOldestVersion = 1;
// Version 2 header: magic, version, flags, chunk count, index bytes, CRC. Index entries: u8
// type, varint part, varint stream + 2, varint length, u32 CRC (7 to 20 bytes).
inline constexpr uint32_t kContainerHeaderBytes = 20;
inline constexpr uint32_t kContainerMaxIndexEntryBytes = 20;
// Version 1 header: magic, version, flags, count, CRC; fixed index entries (type, reserved,
// part, stream, length, CRC).
inline constexpr uint32_t kContainerHeaderBytesV1 = 16;
inline constexpr uint32_t kContainerIndexEntryBytesV1 = 16;
inline constexpr uint32_t kContainerMaxChunks = 1u << 20;
inline constexpr uint32_t kContainerMaxChunkBytes = 1u << 30;
inline constexpr float kMinTangentWeight = 1.0f / 1024;
inline constexpr int kMaxBaseNormalBits = 8;

}  // namespace srwave::format
