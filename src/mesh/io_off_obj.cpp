// OFF (with optional COFF colours) and OBJ (v, f with v/vt/vn forms and negative indices)
// readers.
#include "mesh/io_common.h"

namespace srwave::io_detail {

// ---------------------------------------------------------------------------------------------
// OFF

Result<TriMesh> read_off(const std::string& path, std::string_view data,
                         const ReadOptions& options) {
  TextCursor cur(data.data(), data.data() + data.size(), true);
  std::string_view tok;
  if (!cur.next(tok)) return fail(path, ErrorCode::kParse, "no OFF header (only comments)");
  if (tok.size() < 3 || tok.substr(tok.size() - 3) != "OFF") {
    return fail(path, ErrorCode::kParse,
                fmt::format("not an OFF file (first word is {})", quote(tok)));
  }
  const std::string_view prefix = tok.substr(0, tok.size() - 3);
  if (prefix.find_first_not_of("STCN") != std::string_view::npos) {
    return fail(path, ErrorCode::kUnsupported,
                fmt::format("unsupported OFF variant {} (4OFF / nOFF)", quote(tok)));
  }
  const bool has_normals = prefix.find('N') != std::string_view::npos;
  const bool has_colors = prefix.find('C') != std::string_view::npos;
  int64_t counts[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    if (!cur.next(tok)) {
      if (k == 2) break;  // the edge count is often omitted
      return fail(path, ErrorCode::kParse,
                  "truncated OFF header (expected vertex and face counts)");
    }
    if (k == 0 && tok == "BINARY")
      return fail(path, ErrorCode::kUnsupported, "binary OFF is not supported");
    if (!parse_int(tok, counts[k]) || counts[k] < 0) {
      return fail(path, ErrorCode::kParse,
                  fmt::format("line {}: bad count {} in the OFF header", cur.line(), quote(tok)));
    }
    if (k == 1) {
      // The edge count is optional: accept a header line that ends after the face count.
      std::string_view t2;
      TextCursor probe = cur;
      if (!probe.next_on_line(t2)) break;
    }
  }
  const uint64_t nv = static_cast<uint64_t>(counts[0]), nf = static_cast<uint64_t>(counts[1]);
  // A vertex needs at least "0 0 0\n" and a face "0\n".
  SRWAVE_TRY(check_count(path, "vertices", nv, kMaxVertices, 6, data.size() + 1));
  SRWAVE_TRY(check_count(path, "faces", nf, kMaxFaces, 2, data.size() + 1));

  TriMesh mesh;
  PolygonStats polys(options);
  mesh.positions.resize(nv);
  bool all_colored = has_colors;
  if (has_colors) mesh.colors.resize(nv);
  auto read_number = [&](const char* what, uint64_t i, double& v) -> Status {
    if (!cur.next(tok)) {
      return fail(
          path, ErrorCode::kParse,
          fmt::format("unexpected end of file in {} {} of {}", what, i, what[0] == 'v' ? nv : nf));
    }
    if (!parse_double(tok, v)) {
      return fail(path, ErrorCode::kParse,
                  fmt::format("line {}: cannot parse {} as a number ({} {})", cur.line(),
                              quote(tok), what, i));
    }
    return Ok{};
  };
  for (uint64_t i = 0; i < nv; ++i) {
    Vec3d& p = mesh.positions[i];
    SRWAVE_TRY(read_number("vertex", i, p.x));
    SRWAVE_TRY(read_number("vertex", i, p.y));
    SRWAVE_TRY(read_number("vertex", i, p.z));
    // The rest of the line: optional normal, colour, texture coordinates.
    std::string_view extra[8];
    int n_extra = 0;
    while (n_extra < 8 && cur.next_on_line(extra[n_extra])) ++n_extra;
    cur.skip_line();
    if (!all_colored) continue;
    const int first = has_normals ? 3 : 0;
    double c[3];
    bool ok = n_extra >= first + 3;
    bool unit = false;
    for (int k = 0; ok && k < 3; ++k) {
      ok = parse_double(extra[first + k], c[k]);
      unit |= extra[first + k].find_first_of(".eE") != std::string_view::npos;
    }
    if (!ok) {
      all_colored = false;  // colours are optional: keep none rather than some
      continue;
    }
    mesh.colors[i] = color_from(c[0], c[1], c[2], unit);
  }
  if (!all_colored) mesh.colors.clear();

  mesh.triangles.reserve(nf);
  for (uint64_t f = 0; f < nf; ++f) {
    if (!cur.next(tok)) {
      return fail(path, ErrorCode::kParse,
                  fmt::format("unexpected end of file in face {} of {}", f, nf));
    }
    int64_t n = 0;
    if (!parse_int(tok, n) || n < 0) {
      return fail(
          path, ErrorCode::kParse,
          fmt::format("line {}: bad vertex count {} in face {}", cur.line(), quote(tok), f));
    }
    if (n < 3) return too_few_corners(path, f, static_cast<uint64_t>(n));
    const bool keep = n > 3 && polys.keep;
    if (keep && n > kMaxPolygonCorners) return too_many_corners(path, f, static_cast<uint64_t>(n));
    Tri t{};
    for (int64_t k = 0; k < n; ++k) {
      if (!cur.next(tok)) {
        return fail(path, ErrorCode::kParse,
                    fmt::format("unexpected end of file in face {} of {}", f, nf));
      }
      int64_t v = 0;
      if (!parse_int(tok, v)) {
        return fail(
            path, ErrorCode::kParse,
            fmt::format("line {}: bad vertex index {} in face {}", cur.line(), quote(tok), f));
      }
      if (v < 0 || static_cast<uint64_t>(v) >= nv) return index_out_of_range(path, f, v, nv);
      if (k < 3) t[k] = static_cast<uint32_t>(v);
      if (keep) polys.corners.push_back(static_cast<uint32_t>(v));
    }
    cur.skip_line();  // optional face colour
    if (n > 3) {
      polys.add(f, static_cast<uint64_t>(n));
    } else {
      mesh.triangles.push_back(t);
    }
  }
  SRWAVE_TRY(finish(path, mesh, polys));
  return mesh;
}

// ---------------------------------------------------------------------------------------------
// OBJ

Result<TriMesh> read_obj(const std::string& path, std::string_view data,
                         const ReadOptions& options) {
  TriMesh mesh;
  PolygonStats polys(options);
  polys.one_based = true;
  size_t colored = 0;
  size_t line_no = 0;
  // 1-based positive indices may refer to vertices defined later, so their range check waits
  // until the end.
  const char* p = data.data();
  const char* end = p + data.size();
  while (p < end) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
    const char* line_end = nl ? nl : end;
    ++line_no;
    TextCursor cur(p, line_end, true);
    p = nl ? nl + 1 : end;
    std::string_view key;
    if (!cur.next(key)) continue;
    if (key == "v") {
      double val[6];
      int n = 0;
      std::string_view tok;
      while (cur.next(tok)) {
        if (n < 6 && !parse_double(tok, val[n])) {
          return fail(path, ErrorCode::kParse,
                      fmt::format("line {}: cannot parse {} as a number", line_no, quote(tok)));
        }
        ++n;
      }
      if (n < 3) {
        return fail(path, ErrorCode::kParse,
                    fmt::format("line {}: vertex with {} coordinates", line_no, n));
      }
      if (mesh.positions.size() >= kMaxVertices) {
        return fail(path, ErrorCode::kLimit, fmt::format("more than {} vertices", kMaxVertices));
      }
      mesh.positions.push_back({val[0], val[1], val[2]});
      // "v x y z r g b" (colours in [0, 1]); "v x y z w" has a weight, not a colour.
      if (n >= 6) {
        mesh.colors.resize(mesh.positions.size());
        mesh.colors.back() = color_from(val[3], val[4], val[5], true);
        ++colored;
      }
    } else if (key == "f") {
      const size_t face = mesh.triangles.size() + polys.count;
      Tri t{};
      int64_t n = 0;
      std::string_view tok;
      while (cur.next(tok)) {
        const std::string_view num = tok.substr(0, tok.find('/'));  // "v", "v/vt", "v//vn"
        int64_t v = 0;
        if (!parse_int(num, v)) {
          return fail(path, ErrorCode::kParse,
                      fmt::format("line {}: bad face index {}", line_no, quote(tok)));
        }
        const int64_t count = static_cast<int64_t>(mesh.positions.size());
        int64_t idx;
        if (v == 0) {
          return fail(path, ErrorCode::kInvalidMesh,
                      fmt::format("line {}: face {} has vertex index 0 (OBJ indices start at 1)",
                                  line_no, face));
        } else if (v < 0) {
          idx = count + v;
          if (idx < 0) {
            return fail(path, ErrorCode::kInvalidMesh,
                        fmt::format("face {} references vertex {} but only {} vertices precede it",
                                    face, v, count));
          }
        } else {
          idx = v - 1;
          if (static_cast<uint64_t>(idx) >= kMaxVertices) {
            return index_out_of_range(path, face, v, count);
          }
        }
        if (n < 3) t[n] = static_cast<uint32_t>(idx);
        // Kept for a polygon (the first three too, once a fourth comes).
        if (polys.keep && n == 3) polys.corners.insert(polys.corners.end(), t.begin(), t.end());
        if (polys.keep && n >= 3) {
          if (n >= kMaxPolygonCorners) return too_many_corners(path, face, n + 1);
          polys.corners.push_back(static_cast<uint32_t>(idx));
        }
        ++n;
      }
      if (n < 3) return too_few_corners(path, face, static_cast<uint64_t>(n));
      if (n > 3) {
        polys.add(face, static_cast<uint64_t>(n));
      } else {
        if (mesh.triangles.size() >= kMaxFaces) {
          return fail(path, ErrorCode::kLimit, fmt::format("more than {} faces", kMaxFaces));
        }
        mesh.triangles.push_back(t);
      }
    }
    // Everything else (vt, vn, g, o, s, usemtl, mtllib, l, ...) carries nothing we keep.
  }
  if (colored != mesh.positions.size()) mesh.colors.clear();  // some but not all: keep none
  if (polys.count > 0 && !polys.keep) return polygon_error(path, polys);
  const uint64_t nv = mesh.positions.size();
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    for (uint32_t v : mesh.triangles[f]) {
      if (v >= nv) {
        return fail(path, ErrorCode::kInvalidMesh,
                    fmt::format("face {} references vertex {} (1-based) but the mesh has {} "
                                "vertices",
                                f, uint64_t{v} + 1, nv));
      }
    }
  }
  SRWAVE_TRY(finish(path, mesh, polys));
  return mesh;
}

}  // namespace srwave::io_detail
