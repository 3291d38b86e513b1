// The .srw container: chunks of typed bytes with a CRC-32C each, behind an index that says where
// every chunk is, so a server can cut per-patch streams without decoding them and a client can
// use every complete chunk of a truncated download. Encoder and decoder side by side in
// src/codec/container.cpp; layout in docs/format.md. The reader never throws, checks every
// declared size against the limits and the byte count before allocating, and never reads out of
// bounds.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "srwave/result.h"

namespace srwave {

enum class ChunkType : uint8_t {
  kHeader = 1,          // what the file holds (levels, options): the codec's own header
  kBaseMesh = 2,        // the coarsest level, lossless
  kSegmentation = 3,    // patches and clusters of a coarse level, border rule
  kCoefficients = 4,    // a part (quality layer) of one coefficient stream
  kRateDistortion = 5,  // version 2: the encoder's distortion estimate after each part
};
bool is_known_chunk_type(uint8_t type);

struct Chunk {
  ChunkType type = ChunkType::kHeader;
  uint16_t part = 0;    // order of the parts of one stream
  uint32_t stream = 0;  // stream id: a patch id, or the codec's ids for global / border streams
  std::vector<uint8_t> payload;
};

// Serialises the chunks in this order. Fails (kLimit) past the container's limits.
Result<std::string> write_container(std::span<const Chunk> chunks);

enum class ChunkState : uint8_t {
  kComplete,   // all bytes present, CRC verified
  kTruncated,  // the file ends inside it: its bytes so far are given, unverified
  kMissing,    // the file ends before it
};

struct ChunkView {
  ChunkType type;
  uint16_t part;
  uint32_t stream;
  uint64_t offset;  // of the payload, in the file
  uint32_t length;  // declared
  uint32_t crc;
  ChunkState state;
  std::span<const uint8_t> bytes;  // what is present (all of it when complete)
};

struct ContainerView {
  uint16_t version = 0;
  std::vector<ChunkView> chunks;
  bool truncated = false;  // the file ends before its last chunk does
  uint64_t full_size = 0;  // size of the complete file
};

// Reads a complete file or any prefix of one that holds the header and the index. A CRC mismatch
// of a complete chunk, an index that does not match the header, unknown chunk types, a future
// version, absurd sizes or trailing bytes are errors naming `name` and the chunk.
Result<ContainerView> read_container(std::span<const uint8_t> bytes,
                                     const std::string& name = "container");

}  // namespace srwave
