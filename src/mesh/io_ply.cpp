// PLY reader: ASCII and binary (little / big endian), any property order and types; header
// counts are checked against the file size before anything is allocated.
#include "mesh/io_common.h"

namespace srwave::io_detail {

// ---------------------------------------------------------------------------------------------
// PLY

enum class PlyType : uint8_t {
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kFloat32,
  kFloat64
};

std::optional<PlyType> ply_type(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

bool is_float(PlyType t) {
  return t == PlyType::kFloat32 || t == PlyType::kFloat64;
}

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kUint8;  // item type for lists
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

// What a vertex or face property is used for.
enum class Role : uint8_t { kSkip, kX, kY, kZ, kRed, kGreen, kBlue, kIndices };

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
  std::vector<Role> roles;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  size_t data_offset = 0;
  uint64_t vertex_count = 0;
  bool has_colors = false;
};

Result<PlyHeader> parse_ply_header(const std::string& path, std::string_view data) {
  PlyHeader h;
  size_t pos = 0;
  size_t line_no = 0;
  bool have_format = false;
  for (;;) {
    if (pos >= data.size()) {
      return fail(path, ErrorCode::kParse, "truncated header (no end_header line)");
    }
    size_t nl = data.find('\n', pos);
    if (nl == std::string_view::npos) {
      return fail(path, ErrorCode::kParse, "truncated header (no end_header line)");
    }
    std::string_view line = data.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::vector<std::string_view> tok;
    TextCursor cur(line.data(), line.data() + line.size(), false);
    for (std::string_view t; cur.next(t);) tok.push_back(t);
    if (line_no == 1) {
      if (tok.size() != 1 || tok[0] != "ply") {
        return fail(path, ErrorCode::kParse, "not a PLY file (first line is not 'ply')");
      }
      continue;
    }
    auto bad = [&](std::string_view why) {
      return fail(path, ErrorCode::kParse, fmt::format("header line {}: {}", line_no, why));
    };
    if (tok.empty()) continue;
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") break;
    if (tok[0] == "format") {
      if (tok.size() != 3) return bad("expected 'format <encoding> 1.0'");
      if (tok[1] == "ascii") {
        h.format = PlyFormat::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        h.format = PlyFormat::kBinaryLittle;
      } else if (tok[1] == "binary_big_endian") {
        h.format = PlyFormat::kBinaryBig;
      } else {
        return fail(path, ErrorCode::kUnsupported,
                    fmt::format("header line {}: unknown PLY encoding {}", line_no, quote(tok[1])));
      }
      if (tok[2].substr(0, 1) != "1") {
        return fail(path, ErrorCode::kUnsupported,
                    fmt::format("unsupported PLY version {}", quote(tok[2])));
      }
      have_format = true;
    } else if (tok[0] == "element") {
      uint64_t count = 0;
      if (tok.size() != 3 || !parse_uint(tok[2], count)) {
        return bad("expected 'element <name> <count>'");
      }
      for (const PlyElement& e : h.elements) {
        if (e.name == tok[1]) return bad(fmt::format("element {} declared twice", quote(tok[1])));
      }
      h.elements.push_back({std::string(tok[1]), count, {}, {}});
    } else if (tok[0] == "property") {
      if (h.elements.empty()) return bad("property before any element");
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        auto ct = ply_type(tok[2]);
        auto it = ply_type(tok[3]);
        if (!ct || !it) return bad("unknown property type");
        if (is_float(*ct)) return bad("list count type must be an integer type");
        p = {std::string(tok[4]), *it, true, *ct};
      } else if (tok.size() == 3) {
        auto t = ply_type(tok[1]);
        if (!t) return bad(fmt::format("unknown property type {}", quote(tok[1])));
        p = {std::string(tok[2]), *t, false, PlyType::kUint8};
      } else {
        return bad("expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      h.elements.back().props.push_back(std::move(p));
    } else {
      return bad(fmt::format("unknown keyword {}", quote(tok[0])));
    }
  }
  if (!have_format) return fail(path, ErrorCode::kParse, "PLY header has no format line");
  h.data_offset = pos;

  // Assign roles and check that vertices and faces have what we need.
  bool have_vertex = false, have_face = false;
  for (PlyElement& e : h.elements) {
    e.roles.assign(e.props.size(), Role::kSkip);
    if (e.name == "vertex") {
      have_vertex = true;
      h.vertex_count = e.count;
      int found[6] = {};
      for (size_t i = 0; i < e.props.size(); ++i) {
        static constexpr std::string_view kNames[6] = {"x", "y", "z", "red", "green", "blue"};
        for (int k = 0; k < 6; ++k) {
          if (e.props[i].name != kNames[k]) continue;
          if (e.props[i].is_list) {
            return fail(path, ErrorCode::kParse,
                        fmt::format("vertex property {} is a list", kNames[k]));
          }
          e.roles[i] = static_cast<Role>(static_cast<int>(Role::kX) + k);
          found[k] = 1;
        }
      }
      for (int k = 0; k < 3; ++k) {
        if (!found[k]) {
          return fail(path, ErrorCode::kParse,
                      fmt::format("vertex element has no property {}", "xyz"[k]));
        }
      }
      h.has_colors = found[3] && found[4] && found[5];
    } else if (e.name == "face") {
      have_face = true;
      int lists = 0;
      for (size_t i = 0; i < e.props.size(); ++i) {
        const PlyProperty& p = e.props[i];
        if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
        if (!p.is_list)
          return fail(path, ErrorCode::kParse, "face property vertex_indices is not a list");
        if (is_float(p.type)) {
          return fail(path, ErrorCode::kParse, "face vertex indices have a floating-point type");
        }
        e.roles[i] = Role::kIndices;
        ++lists;
      }
      if (lists != 1) {
        return fail(path, ErrorCode::kParse,
                    "face element needs exactly one list property vertex_indices or vertex_index");
      }
    }
  }
  if (!have_vertex) return fail(path, ErrorCode::kParse, "PLY file has no vertex element");
  if (!have_face)
    return fail(path, ErrorCode::kInvalidMesh, "the mesh has no faces (no face element)");

  // Sizes against limits and the bytes that follow, before allocating.
  const uint64_t available = data.size() - h.data_offset;
  for (const PlyElement& e : h.elements) {
    uint64_t min_bytes = 0;
    for (const PlyProperty& p : e.props) {
      // Binary: fixed size of a scalar, count size of a list. ASCII: a token and a separator.
      min_bytes += h.format == PlyFormat::kAscii ? 2 : ply_size(p.is_list ? p.count_type : p.type);
    }
    const uint64_t limit = e.name == "vertex" ? kMaxVertices
                           : e.name == "face" ? kMaxFaces
                                              : std::numeric_limits<uint64_t>::max();
    const std::string what = e.name == "vertex" ? "vertices"
                             : e.name == "face" ? "faces"
                                                : fmt::format("{} elements", quote(e.name));
    // +1: the last ASCII token needs no separator.
    SRWAVE_TRY(check_count(path, what, e.count, limit, min_bytes,
                           available + (h.format == PlyFormat::kAscii ? 1 : 0)));
  }
  return h;
}

// Binary scalars, byte-swapped when the file's endianness differs from the host's.
class BinarySource {
 public:
  BinarySource(const char* begin, const char* end, bool swap) : p_(begin), end_(end), swap_(swap) {}

  enum Status { kOk, kEnd, kBad };

  Status read_double(PlyType t, double& v) { return read_as(t, v); }
  // Integer types only (the header parser rejects floating-point counts and indices).
  Status read_int(PlyType t, int64_t& v) {
    if (t == PlyType::kFloat32 || t == PlyType::kFloat64) return kBad;
    return read_as(t, v);
  }
  Status skip(PlyType t, uint64_t count) {
    const size_t n = ply_size(t);
    if (count > static_cast<uint64_t>(end_ - p_) / n) return kEnd;
    p_ += count * n;
    return kOk;
  }

 private:
  template <class V>
  Status read_as(PlyType t, V& v) {
    const size_t n = ply_size(t);
    if (static_cast<size_t>(end_ - p_) < n) return kEnd;
    switch (t) {
      case PlyType::kInt8:
        v = static_cast<V>(load<int8_t>());
        break;
      case PlyType::kUint8:
        v = static_cast<V>(load<uint8_t>());
        break;
      case PlyType::kInt16:
        v = static_cast<V>(load<int16_t>());
        break;
      case PlyType::kUint16:
        v = static_cast<V>(load<uint16_t>());
        break;
      case PlyType::kInt32:
        v = static_cast<V>(load<int32_t>());
        break;
      case PlyType::kUint32:
        v = static_cast<V>(load<uint32_t>());
        break;
      case PlyType::kFloat32:
        v = static_cast<V>(load<float>());
        break;
      case PlyType::kFloat64:
        v = static_cast<V>(load<double>());
        break;
    }
    p_ += n;
    return kOk;
  }

  template <class T>
  T load() const {
    char b[sizeof(T)];
    std::memcpy(b, p_, sizeof(T));
    if (swap_) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  const char* p_;
  const char* end_;
  bool swap_;
};

// ASCII values, one whitespace-separated token each.
class AsciiSource {
 public:
  AsciiSource(const char* begin, const char* end) : cur_(begin, end, false) {}
  using Status = BinarySource::Status;

  Status read_double(PlyType type, double& v) {
    std::string_view t;
    if (!cur_.next(t)) return BinarySource::kEnd;
    if (!parse_double(t, v)) return bad(t);
    // A float property holds a float, as it would in a binary file.
    if (type == PlyType::kFloat32 && std::isfinite(v)) v = static_cast<float>(v);
    return BinarySource::kOk;
  }
  Status read_int(PlyType t, int64_t& v) {
    std::string_view tok;
    if (!cur_.next(tok)) return BinarySource::kEnd;
    if (is_float(t)) {
      double d = 0;
      if (!parse_double(tok, d) || !(std::fabs(d) < 9e18)) return bad(tok);
      v = static_cast<int64_t>(d);
      return BinarySource::kOk;
    }
    if (!parse_int(tok, v)) return bad(tok);
    return BinarySource::kOk;
  }
  Status skip(PlyType, uint64_t count) {
    std::string_view t;
    for (uint64_t i = 0; i < count; ++i) {
      if (!cur_.next(t)) return BinarySource::kEnd;
    }
    return BinarySource::kOk;
  }
  std::string bad_token;
  size_t bad_line = 0;

 private:
  Status bad(std::string_view t) {
    bad_token = quote(t);
    bad_line = cur_.line();
    return BinarySource::kBad;
  }
  TextCursor cur_;
};

template <class Source>
Status read_ply_body(const std::string& path, const PlyHeader& h, Source& src, TriMesh& mesh,
                     PolygonStats& polys) {
  constexpr bool kBinary = std::is_same_v<Source, BinarySource>;
  auto problem = [&](BinarySource::Status s, const PlyElement& e, uint64_t i) -> Error {
    if (s == BinarySource::kEnd) {
      return fail(path, ErrorCode::kParse,
                  fmt::format("{}: file ends in {} {} of {}",
                              kBinary ? "truncated binary PLY" : "truncated ASCII PLY", e.name, i,
                              e.count));
    }
    if constexpr (!kBinary) {
      return fail(path, ErrorCode::kParse,
                  fmt::format("line {}: cannot parse {} as a number ({} {})", src.bad_line,
                              src.bad_token, e.name, i));
    }
    return fail(path, ErrorCode::kParse, fmt::format("bad value in {} {}", e.name, i));
  };
#define SRWAVE_PLY_READ(call)                              \
  do {                                                     \
    const auto s_ = (call);                                \
    if (s_ != BinarySource::kOk) return problem(s_, e, i); \
  } while (0)

  for (const PlyElement& e : h.elements) {
    if (e.props.empty()) continue;  // nothing to read, however large the count
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    if (is_vertex) {
      mesh.positions.resize(e.count);
      if (h.has_colors) mesh.colors.resize(e.count);
    }
    if (is_face) mesh.triangles.reserve(e.count);
    for (uint64_t i = 0; i < e.count; ++i) {
      double xyz[3] = {0, 0, 0}, rgb[3] = {0, 0, 0};
      bool rgb_unit = false;
      for (size_t k = 0; k < e.props.size(); ++k) {
        const PlyProperty& p = e.props[k];
        const Role role = e.roles[k];
        if (p.is_list) {
          int64_t n = 0;
          SRWAVE_PLY_READ(src.read_int(p.count_type, n));
          if (n < 0) {
            return fail(path, ErrorCode::kParse,
                        fmt::format("negative list length {} in {} {}", n, e.name, i));
          }
          if (role != Role::kIndices) {
            SRWAVE_PLY_READ(src.skip(p.type, static_cast<uint64_t>(n)));
            continue;
          }
          if (n != 3) {
            if (n < 3) return too_few_corners(path, i, static_cast<uint64_t>(n));
            if (!polys.keep) {
              polys.add(i, static_cast<uint64_t>(n));
              SRWAVE_PLY_READ(src.skip(p.type, static_cast<uint64_t>(n)));
              continue;
            }
            if (n > kMaxPolygonCorners) return too_many_corners(path, i, static_cast<uint64_t>(n));
            for (int64_t c = 0; c < n; ++c) {
              int64_t v = 0;
              SRWAVE_PLY_READ(src.read_int(p.type, v));
              if (v < 0 || static_cast<uint64_t>(v) >= h.vertex_count) {
                return index_out_of_range(path, i, v, h.vertex_count);
              }
              polys.corners.push_back(static_cast<uint32_t>(v));
            }
            polys.add(i, static_cast<uint64_t>(n));
            continue;
          }
          Tri t;
          for (int c = 0; c < 3; ++c) {
            int64_t v = 0;
            SRWAVE_PLY_READ(src.read_int(p.type, v));
            if (v < 0 || static_cast<uint64_t>(v) >= h.vertex_count) {
              return index_out_of_range(path, i, v, h.vertex_count);
            }
            t[c] = static_cast<uint32_t>(v);
          }
          mesh.triangles.push_back(t);
        } else if (role == Role::kSkip) {
          SRWAVE_PLY_READ(src.skip(p.type, 1));
        } else if (role <= Role::kZ) {
          SRWAVE_PLY_READ(src.read_double(p.type, xyz[static_cast<int>(role) - 1]));
        } else {
          SRWAVE_PLY_READ(src.read_double(p.type, rgb[static_cast<int>(role) - 4]));
          rgb_unit = is_float(p.type);
        }
      }
      if (is_vertex) {
        mesh.positions[i] = {xyz[0], xyz[1], xyz[2]};
        if (h.has_colors) mesh.colors[i] = color_from(rgb[0], rgb[1], rgb[2], rgb_unit);
      }
    }
  }
#undef SRWAVE_PLY_READ
  return Ok{};
}

Result<TriMesh> read_ply(const std::string& path, std::string_view data,
                         const ReadOptions& options) {
  auto header = parse_ply_header(path, data);
  if (!header) return header.error();
  const PlyHeader& h = *header;
  TriMesh mesh;
  PolygonStats polys(options);
  const char* begin = data.data() + h.data_offset;
  const char* end = data.data() + data.size();
  if (h.format == PlyFormat::kAscii) {
    AsciiSource src(begin, end);
    SRWAVE_TRY(read_ply_body(path, h, src, mesh, polys));
  } else {
    const bool file_little = h.format == PlyFormat::kBinaryLittle;
    BinarySource src(begin, end, file_little != (std::endian::native == std::endian::little));
    SRWAVE_TRY(read_ply_body(path, h, src, mesh, polys));
  }
  SRWAVE_TRY(finish(path, mesh, polys));
  return mesh;
}

}  // namespace srwave::io_detail
