// Shared pieces of the mesh readers (src/mesh/io_*.cpp): error helpers, number parsing, a text
// cursor, polygon accounting and size limits. Private to the mesh module.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <limits>
#include <optional>
#include <string_view>
#include <type_traits>
#include <unordered_map>

#include "srwave/mesh_io.h"

namespace srwave::io_detail {

// Indices are uint32 with UINT32_MAX reserved (kNoIndex); halfedges 3 f + k are uint32 too.
constexpr uint64_t kMaxVertices = UINT32_MAX - 1;
constexpr uint64_t kMaxFaces = UINT32_MAX / 3;

inline Error fail(const std::string& path, ErrorCode code, std::string_view what) {
  return make_error(code, fmt::format("{}: {}", path, what));
}

// File content quoted in a message: short, printable, one line.
inline std::string quote(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 32)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? c : '?';
  }
  if (s.size() > 32) out += "...";
  return "'" + out + "'";
}

inline bool parse_double(std::string_view tok, double& v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (end != tok.data() + tok.size() || tok.empty()) return false;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves v unset on overflow and underflow; strtod gives inf or the denormal.
    v = std::strtod(std::string(tok).c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

inline bool parse_int(std::string_view tok, int64_t& v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && end == tok.data() + tok.size() && !tok.empty();
}

inline bool parse_uint(std::string_view tok, uint64_t& v) {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  const auto [end, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && end == tok.data() + tok.size() && !tok.empty();
}

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// Whitespace tokenizer over a byte range, tracking line numbers for messages.
class TextCursor {
 public:
  TextCursor(const char* begin, const char* end, bool hash_comments)
      : p_(begin), end_(end), comments_(hash_comments) {}

  // Next token, crossing lines.
  bool next(std::string_view& tok) {
    for (;;) {
      while (p_ < end_ && is_space(*p_)) {
        if (*p_ == '\n') ++line_;
        ++p_;
      }
      if (comments_ && p_ < end_ && *p_ == '#') {
        skip_line();
        continue;
      }
      break;
    }
    return take(tok);
  }
  // Next token on the current line only; leaves the newline unconsumed.
  bool next_on_line(std::string_view& tok) {
    while (p_ < end_ && is_space(*p_) && *p_ != '\n') ++p_;
    if (p_ == end_ || *p_ == '\n' || (comments_ && *p_ == '#')) return false;
    return take(tok);
  }
  void skip_line() {
    const void* nl = std::memchr(p_, '\n', static_cast<size_t>(end_ - p_));
    if (nl == nullptr) {
      p_ = end_;
    } else {
      p_ = static_cast<const char*>(nl) + 1;
      ++line_;
    }
  }
  size_t line() const { return line_; }

 private:
  bool take(std::string_view& tok) {
    if (p_ == end_) return false;
    const char* start = p_;
    while (p_ < end_ && !is_space(*p_) && !(comments_ && *p_ == '#')) ++p_;
    tok = std::string_view(start, static_cast<size_t>(p_ - start));
    return true;
  }
  const char* p_;
  const char* end_;
  size_t line_ = 1;
  bool comments_;
};

// Polygon faces are counted over the whole file so the message can say how many there are;
// with ReadOptions::triangulate_polygons their corners are kept for finish() to triangulate.
struct PolygonStats {
  size_t count = 0;
  size_t first_face = 0;
  uint64_t first_size = 0;
  bool keep = false;
  bool one_based = false;         // the file's indices start at 1 (OBJ): for the messages
  std::vector<uint32_t> corners;  // kept polygons' corners, one polygon after another
  std::vector<uint32_t> sizes;    // per kept polygon
  std::vector<size_t> faces;      // per kept polygon: its face index in the file

  explicit PolygonStats(const ReadOptions& options = {}) : keep(options.triangulate_polygons) {}
  // A polygon of `size` corners; a reader that keeps them pushes the corners first.
  void add(size_t face, uint64_t size) {
    if (count++ == 0) first_face = face, first_size = size;
    if (keep) {
      sizes.push_back(static_cast<uint32_t>(size));
      faces.push_back(face);
    }
  }
};

inline Error polygon_error(const std::string& path, const PolygonStats& polys) {
  return fail(
      path, ErrorCode::kInvalidMesh,
      fmt::format("{} polygon face{} (first: face {} with {} vertices); srwave needs "
                  "triangles: triangulate the mesh first (srwave --triangulate)",
                  polys.count, polys.count == 1 ? "" : "s", polys.first_face, polys.first_size));
}

inline Error too_few_corners(const std::string& path, size_t face, uint64_t n) {
  return fail(path, ErrorCode::kInvalidMesh, fmt::format("face {} has only {} vertices", face, n));
}

inline Error index_out_of_range(const std::string& path, size_t face, int64_t index,
                                uint64_t count) {
  return fail(
      path, ErrorCode::kInvalidMesh,
      fmt::format("face {} references vertex {} but the mesh has {} vertices", face, index, count));
}

inline Error too_many_corners(const std::string& path, size_t face, uint64_t n) {
  return fail(path, ErrorCode::kLimit,
              fmt::format("face {} has {} vertices, more than the {} a polygon may have", face, n,
                          kMaxPolygonCorners));
}

// Appends the triangles of the kept polygons (triangulate.cpp).
Status triangulate_polygons(const std::string& path, TriMesh& mesh, const PolygonStats& polys);

// The checks every reader ends with (and the triangulation of kept polygons).
inline Status finish(const std::string& path, TriMesh& mesh, const PolygonStats& polys) {
  if (polys.count > 0 && !polys.keep) return polygon_error(path, polys);
  if (polys.count > 0) SRWAVE_TRY(triangulate_polygons(path, mesh, polys));
  if (mesh.triangles.empty()) return fail(path, ErrorCode::kInvalidMesh, "the mesh has no faces");
  return check_mesh_arrays(mesh, path);
}

// Declared counts are checked against the limits and against what the remaining bytes could
// hold (each entry needs at least `min_bytes`), before anything is reserved.
inline Status check_count(const std::string& path, std::string_view what, uint64_t count,
                          uint64_t limit, uint64_t min_bytes, uint64_t available) {
  if (count > limit) {
    return fail(path, ErrorCode::kLimit,
                fmt::format("header declares {} {}, above the limit of {}", count, what, limit));
  }
  if (min_bytes > 0 && count > available / min_bytes) {
    return fail(path, ErrorCode::kParse,
                fmt::format("truncated or corrupt: header declares {} {} (at least {} bytes) but "
                            "only {} bytes follow",
                            count, what, count * min_bytes, available));
  }
  return Ok{};
}

inline Rgb8 color_from(double r, double g, double b, bool unit_range) {
  auto c = [unit_range](double v) {
    if (unit_range) v *= 255.0;
    if (!(v > 0)) return uint8_t{0};  // also NaN
    return static_cast<uint8_t>(std::lround(std::min(v, 255.0)));
  };
  return {c(r), c(g), c(b)};
}

Result<TriMesh> read_ply(const std::string& path, std::string_view data,
                         const ReadOptions& options);
Result<TriMesh> read_off(const std::string& path, std::string_view data,
                         const ReadOptions& options);
Result<TriMesh> read_obj(const std::string& path, std::string_view data,
                         const ReadOptions& options);
// STL facets are triangles: a polygon facet stays an error.
Result<TriMesh> read_stl(const std::string& path, std::string_view data,
                         const ReadOptions& options);

}  // namespace srwave::io_detail
