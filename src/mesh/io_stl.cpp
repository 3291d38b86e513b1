// STL reader, binary and ASCII: corners with bit-identical coordinates are welded into one
// vertex, numbered in order of first appearance.
#include "mesh/io_common.h"

namespace srwave::io_detail {

// ---------------------------------------------------------------------------------------------
// STL: triangle soup; corners with bitwise-equal coordinates are merged into shared vertices.

struct PointKey {
  double x, y, z;
  bool operator==(const PointKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PointHash {
  size_t operator()(const PointKey& k) const {
    auto h = [](double d) { return std::bit_cast<uint64_t>(d + 0.0); };  // -0 hashes as +0
    uint64_t v = h(k.x) * 0x9E3779B97F4A7C15ull;
    v = (v ^ (v >> 29) ^ h(k.y)) * 0xBF58476D1CE4E5B9ull;
    v = (v ^ (v >> 32) ^ h(k.z)) * 0x94D049BB133111EBull;
    return static_cast<size_t>(v ^ (v >> 31));
  }
};

class StlWelder {
 public:
  explicit StlWelder(size_t facets) { map_.reserve(std::min<size_t>(facets, 1u << 24) * 2); }
  Status add(const std::string& path, size_t facet, const Vec3d (&c)[3], TriMesh& mesh) {
    Tri t;
    for (int k = 0; k < 3; ++k) {
      if (!is_finite(c[k])) {
        return fail(path, ErrorCode::kInvalidMesh,
                    fmt::format("non-finite coordinate at vertex {} of facet {} ({}, {}, {})", k,
                                facet, c[k].x, c[k].y, c[k].z));
      }
      auto [it, inserted] =
          map_.try_emplace(PointKey{c[k].x, c[k].y, c[k].z}, mesh.positions.size());
      if (inserted) mesh.positions.push_back(c[k]);
      t[k] = it->second;
    }
    mesh.triangles.push_back(t);
    return Ok{};
  }

 private:
  std::unordered_map<PointKey, uint32_t, PointHash> map_;
};

Result<TriMesh> read_stl_binary(const std::string& path, std::string_view data) {
  if (data.size() < 84) {
    return fail(
        path, ErrorCode::kParse,
        fmt::format("truncated binary STL ({} bytes, the header alone needs 84)", data.size()));
  }
  uint32_t n = 0;
  std::memcpy(&n, data.data() + 80, 4);
  if constexpr (std::endian::native == std::endian::big) n = __builtin_bswap32(n);
  SRWAVE_TRY(check_count(path, "facets", n, kMaxFaces, 50, data.size() - 84));
  TriMesh mesh;
  mesh.triangles.reserve(n);
  StlWelder welder(n);
  const char* p = data.data() + 84;
  for (uint32_t f = 0; f < n; ++f, p += 50) {
    Vec3d c[3];
    for (int k = 0; k < 3; ++k) {
      float xyz[3];
      std::memcpy(xyz, p + 12 + 12 * k, 12);  // after the 12-byte normal
      if constexpr (std::endian::native == std::endian::big) {
        for (float& v : xyz)
          v = std::bit_cast<float>(__builtin_bswap32(std::bit_cast<uint32_t>(v)));
      }
      c[k] = {xyz[0], xyz[1], xyz[2]};
    }
    SRWAVE_TRY(welder.add(path, f, c, mesh));
  }
  SRWAVE_TRY(finish(path, mesh, PolygonStats()));
  return mesh;
}

Result<TriMesh> read_stl_ascii(const std::string& path, std::string_view data) {
  TextCursor cur(data.data(), data.data() + data.size(), false);
  TriMesh mesh;
  PolygonStats polys;
  StlWelder welder(data.size() / 256);
  std::string_view tok;
  bool in_facet = false, ended = false;
  int corners = 0;
  size_t facet = 0;
  Vec3d c[3];
  auto unexpected = [&](std::string_view t) {
    return fail(path, ErrorCode::kParse,
                fmt::format("line {}: unexpected {}", cur.line(), quote(t)));
  };
  while (cur.next(tok)) {
    if (tok == "solid" || tok == "endsolid") {
      if (in_facet) return unexpected(tok);
      ended = tok == "endsolid";
      cur.skip_line();  // the solid's name
    } else if (tok == "facet") {
      if (in_facet) return unexpected(tok);
      in_facet = true;
      ended = false;
      corners = 0;
      cur.skip_line();  // the normal, recomputed by whoever needs it
    } else if (tok == "outer") {
      if (!in_facet || !cur.next(tok) || tok != "loop") return unexpected(tok);
    } else if (tok == "vertex") {
      if (!in_facet) return unexpected(tok);
      double v[3];
      for (double& x : v) {
        if (!cur.next(tok)) {
          return fail(path, ErrorCode::kParse,
                      fmt::format("truncated ASCII STL: file ends in facet {}", facet));
        }
        if (!parse_double(tok, x)) {
          return fail(path, ErrorCode::kParse,
                      fmt::format("line {}: cannot parse {} as a number", cur.line(), quote(tok)));
        }
      }
      if (corners < 3) c[corners] = {v[0], v[1], v[2]};
      ++corners;
    } else if (tok == "endloop") {
      if (!in_facet) return unexpected(tok);
    } else if (tok == "endfacet") {
      if (!in_facet) return unexpected(tok);
      in_facet = false;
      if (corners < 3) return too_few_corners(path, facet, static_cast<uint64_t>(corners));
      if (corners > 3) {
        polys.add(facet, static_cast<uint64_t>(corners));
      } else {
        if (mesh.triangles.size() >= kMaxFaces) {
          return fail(path, ErrorCode::kLimit, fmt::format("more than {} facets", kMaxFaces));
        }
        SRWAVE_TRY(welder.add(path, facet, c, mesh));
      }
      ++facet;
    } else {
      return unexpected(tok);
    }
  }
  // Requiring endsolid is what tells a truncated file from a complete one.
  if (in_facet || !ended) {
    return fail(path, ErrorCode::kParse,
                fmt::format("truncated ASCII STL: file ends {} facet {} (no endsolid)",
                            in_facet ? "in" : "after", facet));
  }
  SRWAVE_TRY(finish(path, mesh, polys));
  return mesh;
}

Result<TriMesh> read_stl(const std::string& path, std::string_view data, const ReadOptions&) {
  // Binary STL files may also start with "solid"; the exact binary size settles it.
  bool binary = true;
  if (data.substr(0, 5) == "solid") {
    binary = false;
    if (data.size() >= 84) {
      uint32_t n = 0;
      std::memcpy(&n, data.data() + 80, 4);
      if constexpr (std::endian::native == std::endian::big) n = __builtin_bswap32(n);
      binary = data.size() == 84 + 50 * uint64_t{n};
    }
  }
  return binary ? read_stl_binary(path, data) : read_stl_ascii(path, data);
}

}  // namespace srwave::io_detail
