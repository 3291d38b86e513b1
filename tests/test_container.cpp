#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "srwave/checksum.h"
#include "srwave/container.h"
#include "srwave/format.h"

namespace srwave {
namespace {

std::vector<Chunk> sample_chunks() {
  std::vector<Chunk> chunks;
  chunks.push_back({ChunkType::kHeader, 0, 0, {1, 2, 3, 4}});
  chunks.push_back({ChunkType::kBaseMesh, 0, 0, std::vector<uint8_t>(37, 7)});
  chunks.push_back({ChunkType::kSegmentation, 0, 0, {}});
  for (uint16_t part = 0; part < 3; ++part)
    for (uint32_t stream = 0; stream < 2; ++stream) {
      std::vector<uint8_t> payload(10 + 5 * part + stream);
      for (size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<uint8_t>(i * 31 + part);
      chunks.push_back({ChunkType::kCoefficients, part, stream, payload});
    }
  return chunks;
}

std::vector<uint8_t> bytes_of(const std::string& s) {
  return {s.begin(), s.end()};
}

TEST(Container, RoundTripAndIndex) {
  const auto chunks = sample_chunks();
  auto file = write_container(chunks);
  ASSERT_TRUE(file.ok());
  const auto bytes = bytes_of(*file);
  auto view = read_container(bytes);
  ASSERT_TRUE(view.ok()) << view.error().message;
  EXPECT_FALSE(view->truncated);
  EXPECT_EQ(view->full_size, bytes.size());
  ASSERT_EQ(view->chunks.size(), chunks.size());
  for (size_t i = 0; i < chunks.size(); ++i) {
    const ChunkView& c = view->chunks[i];
    EXPECT_EQ(c.state, ChunkState::kComplete);
    EXPECT_EQ(c.type, chunks[i].type);
    EXPECT_EQ(c.part, chunks[i].part);
    EXPECT_EQ(c.stream, chunks[i].stream);
    EXPECT_EQ(std::vector<uint8_t>(c.bytes.begin(), c.bytes.end()), chunks[i].payload);
    // A server can slice by offset and length without decoding anything.
    EXPECT_EQ(0, std::memcmp(bytes.data() + c.offset, chunks[i].payload.data(), c.length));
  }
}

TEST(Container, EveryPrefixIsAnErrorOrItsCompleteChunks) {
  const auto chunks = sample_chunks();
  const auto bytes = bytes_of(*write_container(chunks));
  const size_t index_end = read_container(bytes)->chunks.front().offset;
  for (size_t n = 0; n < bytes.size(); ++n) {
    auto view = read_container(std::span<const uint8_t>(bytes.data(), n), "cut");
    if (n < index_end) {
      ASSERT_FALSE(view.ok()) << n;
      EXPECT_NE(view.error().message.find("truncated"), std::string::npos) << view.error().message;
      continue;
    }
    ASSERT_TRUE(view.ok()) << n << ": " << view.error().message;
    EXPECT_TRUE(view->truncated);
    // Complete chunks form a prefix of the list; then at most one truncated chunk.
    size_t i = 0;
    while (i < chunks.size() && view->chunks[i].state == ChunkState::kComplete) ++i;
    if (i < chunks.size() && view->chunks[i].state == ChunkState::kTruncated) {
      EXPECT_LT(view->chunks[i].bytes.size(), chunks[i].payload.size());
      ++i;
    }
    for (; i < chunks.size(); ++i) EXPECT_EQ(view->chunks[i].state, ChunkState::kMissing) << n;
  }
}

TEST(Container, EveryFlippedByteIsDetected) {
  const auto bytes = bytes_of(*write_container(sample_chunks()));
  for (size_t i = 0; i < bytes.size(); ++i) {
    auto bad = bytes;
    bad[i] ^= 0x20;
    auto view = read_container(bad);
    ASSERT_FALSE(view.ok()) << "byte " << i;
  }
}

TEST(Container, BadHeadersAndLimits) {
  auto bytes = bytes_of(*write_container(sample_chunks()));
  auto with = [&](size_t offset, uint32_t value, size_t width) {
    auto b = bytes;
    std::memcpy(b.data() + offset, &value, width);
    const uint32_t crc = crc32c(b.data(), 16);
    std::memcpy(b.data() + 16, &crc, 4);
    return b;
  };
  auto expect = [](const std::vector<uint8_t>& b, ErrorCode code, const std::string& words) {
    auto v = read_container(b, "f");
    ASSERT_FALSE(v.ok());
    EXPECT_EQ(v.error().code, code) << v.error().message;
    EXPECT_NE(v.error().message.find(words), std::string::npos) << v.error().message;
  };
  expect(with(4, 9, 2), ErrorCode::kUnsupported, "version 9");
  expect(with(8, 0xffffffffu, 4), ErrorCode::kLimit, "chunks exceed");
  expect(with(8, 1000, 4), ErrorCode::kCorrupt, "chunk index ends early");
  expect(with(12, 1000, 4), ErrorCode::kCorrupt, "larger than its entries");
  expect(std::vector<uint8_t>(bytes.begin(), bytes.begin() + 30), ErrorCode::kParse,
         "truncated chunk index");
  auto trailing = bytes;
  trailing.push_back(0);
  expect(trailing, ErrorCode::kCorrupt, "trailing");
  expect(bytes_of("OFF\n3 1 0\n0 0 0\n"), ErrorCode::kParse, "bad magic");
  expect({}, ErrorCode::kParse, "truncated header");
  std::vector<Chunk> huge = {{ChunkType::kHeader, 0, 0, {}}};
  EXPECT_TRUE(write_container(huge).ok());
  const std::vector<Chunk> none;
  auto empty = read_container(bytes_of(*write_container(none)));
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->chunks.empty());
}

// Version 1 (released before the codec payloads existed) is decoded forever: same chunks.
TEST(Container, GoldenVersion1) {
  const std::string path = std::string(SRWAVE_TEST_DATA) + "/golden/container_v1.srw";
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  ASSERT_FALSE(s.str().empty()) << "missing " << path;
  auto view = read_container(bytes_of(s.str()), path);
  ASSERT_TRUE(view.ok()) << view.error().message;
  EXPECT_EQ(view->version, 1);
  const std::vector<Chunk> expected = sample_chunks();
  ASSERT_EQ(view->chunks.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(view->chunks[i].type, expected[i].type);
    EXPECT_EQ(view->chunks[i].stream, expected[i].stream);
    EXPECT_EQ(view->chunks[i].part, expected[i].part);
    EXPECT_TRUE(std::ranges::equal(view->chunks[i].bytes, expected[i].payload));
  }
}

// A version-1 file (fixed 16-byte index entries) cannot hold a distortion table (type 5 came
// with version 2).
TEST(Container, Version1RejectsNewChunkType) {
  std::string v1;
  auto put32 = [&](uint32_t x) { v1.append(reinterpret_cast<const char*>(&x), 4); };
  v1 += "SRWV";
  v1 += std::string("\x01\x00\x00\x00", 4);
  put32(1);
  put32(crc32c(v1.data(), 12));
  const std::string entry("\x05\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00", 12);
  const uint32_t empty_crc = crc32c(nullptr, 0);
  std::string index = entry + std::string(reinterpret_cast<const char*>(&empty_crc), 4);
  v1 += index;
  put32(crc32c(index.data(), index.size()));
  auto view = read_container(bytes_of(v1));
  ASSERT_FALSE(view.ok());
  EXPECT_NE(view.error().message.find("unknown type 5"), std::string::npos) << view.error().message;
  v1[16] = 4;  // the same file with a coefficient chunk is a valid version-1 file
  index[0] = 4;
  const uint32_t crc = crc32c(index.data(), index.size());
  std::memcpy(v1.data() + 32, &crc, 4);
  EXPECT_TRUE(read_container(bytes_of(v1)).ok());
}

// Version 2 index entries are varints: a small chunk costs 9 bytes of index, not 16.
TEST(Container, Version2IndexIsCompact) {
  const auto chunks = sample_chunks();
  const std::string file = *write_container(chunks);
  size_t payload = 0;
  for (const Chunk& c : chunks) payload += c.payload.size();
  EXPECT_EQ(file.size(), format::kContainerHeaderBytes + 8 * chunks.size() + 4 + payload);
  std::vector<Chunk> big = {
      {ChunkType::kCoefficients, 300, UINT32_MAX, std::vector<uint8_t>(20000)}};
  auto view = read_container(bytes_of(*write_container(big)));
  ASSERT_TRUE(view.ok());
  EXPECT_EQ(view->chunks[0].part, 300);
  EXPECT_EQ(view->chunks[0].stream, UINT32_MAX);
  EXPECT_EQ(view->chunks[0].length, 20000u);
}

}  // namespace
}  // namespace srwave
