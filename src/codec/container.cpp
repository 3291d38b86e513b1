#include "srwave/container.h"

#include <fmt/format.h>

#include <cstring>

#include "mesh/little_endian.h"
#include "srwave/checksum.h"
#include "srwave/format.h"

namespace srwave {
using le::get;
using le::put;

bool is_known_chunk_type(uint8_t type) {
  return type >= static_cast<uint8_t>(ChunkType::kHeader) &&
         type <= static_cast<uint8_t>(ChunkType::kRateDistortion);
}

namespace {

// Version 2 index fields: LEB128 varints (7 bits a byte, low first), at most 5 bytes for 32 bits.
void put_varint(std::string& out, uint32_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7F) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}

// Reads a varint at p[pos] within [0, end); false on a truncated or over-long one.
bool get_varint(const uint8_t* p, uint64_t end, uint64_t& pos, uint32_t& v) {
  v = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    if (pos >= end) return false;
    const uint8_t b = p[pos++];
    if (shift == 28 && (b & 0xF0)) return false;  // more than 32 bits
    v |= static_cast<uint32_t>(b & 0x7F) << shift;
    if (!(b & 0x80)) return true;
  }
  return false;
}

// Stream ids as varints: the global and border streams (the largest ids) come out small.
uint32_t stream_code(uint32_t stream) {
  return stream + 2;
}
uint32_t stream_of_code(uint32_t code) {
  return code - 2;
}

struct IndexEntry {
  uint8_t type;
  uint16_t part;
  uint32_t stream, length, crc;
};

}  // namespace

Result<std::string> write_container(std::span<const Chunk> chunks) {
  if (chunks.size() > format::kContainerMaxChunks)
    return make_error(ErrorCode::kLimit, fmt::format("{} chunks exceed the limit of {}",
                                                     chunks.size(), format::kContainerMaxChunks));
  std::string index;
  for (const Chunk& c : chunks) {
    if (c.payload.size() > format::kContainerMaxChunkBytes)
      return make_error(ErrorCode::kLimit,
                        fmt::format("a chunk of {} bytes exceeds the limit of {}", c.payload.size(),
                                    format::kContainerMaxChunkBytes));
    put<uint8_t>(index, static_cast<uint8_t>(c.type));
    put_varint(index, c.part);
    put_varint(index, stream_code(c.stream));
    put_varint(index, static_cast<uint32_t>(c.payload.size()));
    put<uint32_t>(index, crc32c(c.payload.data(), c.payload.size()));
  }
  const auto index_bytes = static_cast<uint32_t>(index.size());
  put<uint32_t>(index, crc32c(index.data(), index.size()));
  std::string out;
  out.append(format::kContainerMagic, 4);
  put<uint16_t>(out, format::kContainerVersion);
  put<uint16_t>(out, 0);
  put<uint32_t>(out, static_cast<uint32_t>(chunks.size()));
  put<uint32_t>(out, index_bytes);
  put<uint32_t>(out, crc32c(out.data(), out.size()));
  out += index;
  for (const Chunk& c : chunks)
    out.append(reinterpret_cast<const char*>(c.payload.data()), c.payload.size());
  return out;
}

Result<ContainerView> read_container(std::span<const uint8_t> bytes, const std::string& name) {
  auto fail = [&](ErrorCode code, const std::string& what) {
    return make_error(code, fmt::format("{}: {}", name, what));
  };
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), format::kContainerMagic, 4) != 0)
    return fail(ErrorCode::kParse, "not an srwave file (bad magic)");
  if (bytes.size() < 8) return fail(ErrorCode::kParse, "truncated header");
  const uint8_t* p = bytes.data();
  const uint16_t version = get<uint16_t>(p + 4);
  // The header's size depends on the version; check the version once the CRC is known good.
  const uint32_t header_bytes =
      version == 1 ? format::kContainerHeaderBytesV1 : format::kContainerHeaderBytes;
  if (bytes.size() < header_bytes) return fail(ErrorCode::kParse, "truncated header");
  if (get<uint32_t>(p + header_bytes - 4) != crc32c(p, header_bytes - 4))
    return fail(ErrorCode::kCorrupt, "header checksum mismatch (corrupted file)");
  if (version < format::kContainerOldestVersion || version > format::kContainerVersion)
    return fail(ErrorCode::kUnsupported,
                fmt::format("format version {} is not supported (this srwave reads versions {} to "
                            "{})",
                            version, format::kContainerOldestVersion, format::kContainerVersion));
  if (get<uint16_t>(p + 6) != 0) return fail(ErrorCode::kCorrupt, "unknown flags");
  const uint32_t count = get<uint32_t>(p + 8);
  if (count > format::kContainerMaxChunks)
    return fail(ErrorCode::kLimit, fmt::format("{} chunks exceed the limit of {}", count,
                                               format::kContainerMaxChunks));
  const uint64_t index_bytes =
      version == 1 ? uint64_t{format::kContainerIndexEntryBytesV1} * count : get<uint32_t>(p + 12);
  if (version > 1 && index_bytes > uint64_t{format::kContainerMaxIndexEntryBytes} * count)
    return fail(ErrorCode::kCorrupt, "chunk index larger than its entries can be");
  const uint64_t index_end = header_bytes + index_bytes + 4;
  if (bytes.size() < index_end) return fail(ErrorCode::kParse, "truncated chunk index");
  if (get<uint32_t>(p + index_end - 4) != crc32c(p + header_bytes, index_bytes))
    return fail(ErrorCode::kCorrupt, "chunk index checksum mismatch (corrupted file)");
  std::vector<IndexEntry> entries;
  entries.reserve(count);
  uint64_t pos = header_bytes;
  const uint64_t end = header_bytes + index_bytes;
  for (uint32_t i = 0; i < count; ++i) {
    IndexEntry e{};
    if (version == 1) {
      const uint8_t* q = p + pos;
      if (q[1] != 0)
        return fail(ErrorCode::kCorrupt, fmt::format("chunk {}: reserved byte set", i));
      e = {q[0], get<uint16_t>(q + 2), get<uint32_t>(q + 4), get<uint32_t>(q + 8),
           get<uint32_t>(q + 12)};
      pos += format::kContainerIndexEntryBytesV1;
    } else {
      uint32_t part = 0, stream = 0;
      if (pos >= end) return fail(ErrorCode::kCorrupt, "chunk index ends early");
      e.type = p[pos++];
      if (!get_varint(p, end, pos, part) || part > UINT16_MAX || !get_varint(p, end, pos, stream) ||
          !get_varint(p, end, pos, e.length) || end - pos < 4)
        return fail(ErrorCode::kCorrupt, fmt::format("chunk {}: malformed index entry", i));
      e.part = static_cast<uint16_t>(part);
      e.stream = stream_of_code(stream);
      e.crc = get<uint32_t>(p + pos);
      pos += 4;
    }
    if (!is_known_chunk_type(e.type) ||
        (version == 1 && e.type == static_cast<uint8_t>(ChunkType::kRateDistortion)))
      return fail(ErrorCode::kCorrupt, fmt::format("chunk {} has unknown type {}", i, e.type));
    entries.push_back(e);
  }
  if (pos != end) return fail(ErrorCode::kCorrupt, "chunk index has extra bytes");
  ContainerView view;
  view.version = version;
  view.chunks.reserve(count);
  uint64_t offset = index_end;
  for (uint32_t i = 0; i < count; ++i) {
    const IndexEntry& e = entries[i];
    ChunkView c{static_cast<ChunkType>(e.type), e.part, e.stream, offset, e.length, e.crc,
                ChunkState::kMissing,           {}};
    if (c.length > format::kContainerMaxChunkBytes)
      return fail(ErrorCode::kLimit,
                  fmt::format("chunk {} of {} bytes exceeds the limit", i, c.length));
    if (offset + c.length <= bytes.size()) {
      c.bytes = bytes.subspan(offset, c.length);
      if (crc32c(c.bytes.data(), c.bytes.size()) != c.crc)
        return fail(ErrorCode::kCorrupt,
                    fmt::format("chunk {} (type {}, stream {}, part {}) checksum mismatch", i,
                                e.type, c.stream, c.part));
      c.state = ChunkState::kComplete;
    } else if (offset < bytes.size()) {
      c.bytes = bytes.subspan(offset);
      c.state = ChunkState::kTruncated;
      view.truncated = true;
    } else {
      view.truncated = true;
    }
    offset += c.length;
    view.chunks.push_back(c);
  }
  view.full_size = offset;
  if (bytes.size() > offset)
    return fail(ErrorCode::kCorrupt,
                fmt::format("{} trailing bytes after the last chunk", bytes.size() - offset));
  return view;
}

}  // namespace srwave
