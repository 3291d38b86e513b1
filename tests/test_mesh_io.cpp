// Mesh I/O: round trips in every format and encoding, the CGAL sample meshes, and bad input of
// every kind (which must give a one-line error naming the file, never a crash or a hang).
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include "srwave/file_util.h"
#include "srwave/mesh_io.h"
#include "test_support.h"

namespace srwave {
namespace {

namespace fs = std::filesystem;
using testing::temp_dir;

std::string write_bytes(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes `bytes` to a fresh file named `name` and reads it back.
Result<TriMesh> read_bytes(const std::string& name, std::string_view bytes) {
  return read_mesh(write_bytes(temp_dir() + "/" + name, bytes));
}

// Every error: the expected code, the file named at the start, the problem stated, one line.
void expect_error(const Result<TriMesh>& r, ErrorCode code, const std::string& needle) {
  ASSERT_FALSE(r.ok()) << "expected an error containing '" << needle << "'";
  EXPECT_EQ(error_code_name(r.error().code), std::string(error_code_name(code)))
      << r.error().message;
  EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
}

// Any outcome but a crash: either a valid mesh or a one-line error that names the file.
void expect_sane(const Result<TriMesh>& r, const std::string& path) {
  if (r.ok()) {
    EXPECT_TRUE(check_mesh_arrays(*r, "x").ok());
    EXPECT_FALSE(r->triangles.empty());
    EXPECT_TRUE(r->colors.empty() || r->colors.size() == r->positions.size());
  } else {
    EXPECT_EQ(r.error().message.rfind(path + ": ", 0), 0u) << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
  }
}

// Coordinates that a lossy writer would not reproduce: thirds, tiny and huge magnitudes, -0.
TriMesh awkward_mesh(bool colors) {
  TriMesh m = shapes::sphere(2);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    Vec3d& p = m.positions[i];
    p = p * (1.0 / 3.0) + Vec3d{1e-7 * static_cast<double>(i), 0, 0};
  }
  m.positions[0] = {1e-300, -0.0, 1e300};
  m.positions[1] = {std::numeric_limits<double>::denorm_min(), -123456789.123456789, 0.1};
  if (colors) {
    m.colors.resize(m.positions.size());
    for (size_t i = 0; i < m.colors.size(); ++i) {
      m.colors[i] = {static_cast<uint8_t>(i * 7), static_cast<uint8_t>(255 - i),
                     static_cast<uint8_t>(i % 2 ? 0 : 255)};
    }
  }
  return m;
}

// Rounds to float out of line: GCC 12's SLP vectorizer drops the rounding in
// `p = {float(a), float(b), float(c)}` at -O2 (seen on y), so do it one call at a time.
[[gnu::noinline]] double round_to_float(double v) {
  return static_cast<float>(v);
}

// The same mesh with coordinates representable as float (for STL and float PLY properties).
TriMesh float_mesh() {
  TriMesh m = shapes::sphere(2);
  for (Vec3d& p : m.positions) {
    p = {round_to_float(p.x * 3.7), round_to_float(p.y - 0.1), round_to_float(p.z)};
  }
  return m;
}

void expect_same_mesh(const TriMesh& a, const TriMesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t i = 0; i < a.positions.size(); ++i) {
    // Bitwise, so -0.0 and signalling differences would show.
    ASSERT_EQ(std::bit_cast<uint64_t>(a.positions[i].x), std::bit_cast<uint64_t>(b.positions[i].x))
        << "vertex " << i;
    ASSERT_EQ(std::bit_cast<uint64_t>(a.positions[i].y), std::bit_cast<uint64_t>(b.positions[i].y))
        << "vertex " << i;
    ASSERT_EQ(std::bit_cast<uint64_t>(a.positions[i].z), std::bit_cast<uint64_t>(b.positions[i].z))
        << "vertex " << i;
  }
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.colors, b.colors);
}

// STL has no shared vertices: compare face by face through the positions of the corners.
void expect_same_soup(const TriMesh& a, const TriMesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());  // welding recovered every shared vertex
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (size_t f = 0; f < a.triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.positions[a.triangles[f][k]], b.positions[b.triangles[f][k]]) << "face " << f;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Writers for the formats srwave reads but does not write, and for PLY layouts it does not write.

std::string off_text(const TriMesh& m, bool colors) {
  std::string s = colors ? "COFF\n" : "OFF\n";
  s += "# a comment line\n";
  s += fmt::format("{} {} 0\n", m.vertex_count(), m.face_count());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Vec3d& p = m.positions[i];
    s += fmt::format("{:.17g} {:.17g} {:.17g}", p.x, p.y, p.z);
    if (colors) s += fmt::format(" {} {} {} 255", m.colors[i].r, m.colors[i].g, m.colors[i].b);
    s += i == 0 ? "  # trailing comment\n" : "\n";
  }
  for (const Tri& t : m.triangles) s += fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
  return s;
}

std::string stl_ascii(const TriMesh& m) {
  std::string s = "solid test mesh\n";
  for (const Tri& t : m.triangles) {
    s += "  facet normal 0 0 1\n    outer loop\n";
    for (uint32_t v : t) {
      const Vec3d& p = m.positions[v];
      s += fmt::format("      vertex {:.17g} {:.17g} {:.17g}\n", p.x, p.y, p.z);
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid test mesh\n";
}

std::string stl_binary(const TriMesh& m, std::string_view header = "binary stl") {
  std::string s(80, ' ');
  std::memcpy(s.data(), header.data(), std::min<size_t>(header.size(), 80));
  const uint32_t n = static_cast<uint32_t>(m.face_count());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const Tri& t : m.triangles) {
    float rec[12] = {0, 0, 1};
    for (int k = 0; k < 3; ++k) {
      const Vec3d& p = m.positions[t[k]];
      rec[3 + 3 * k] = static_cast<float>(p.x);
      rec[4 + 3 * k] = static_cast<float>(p.y);
      rec[5 + 3 * k] = static_cast<float>(p.z);
    }
    s.append(reinterpret_cast<const char*>(rec), 48);
    s.append(2, '\0');
  }
  return s;
}

enum class Enc { kAscii, kLittle, kBig };

// Appends one value of a PLY type in the given encoding.
void put_value(std::string& s, Enc enc, std::string_view type, double v) {
  if (enc == Enc::kAscii) {
    if (type == "float") {
      s += fmt::format("{:.9g} ", static_cast<float>(v));
    } else if (type == "double") {
      s += fmt::format("{:.17g} ", v);
    } else {
      s += fmt::format("{} ", static_cast<long long>(v));
    }
    return;
  }
  char b[8];
  size_t n = 0;
  auto store = [&](auto x) {
    n = sizeof(x);
    std::memcpy(b, &x, n);
  };
  if (type == "float") store(static_cast<float>(v));
  if (type == "double") store(v);
  if (type == "uchar") store(static_cast<uint8_t>(v));
  if (type == "char") store(static_cast<int8_t>(v));
  if (type == "ushort") store(static_cast<uint16_t>(v));
  if (type == "short") store(static_cast<int16_t>(v));
  if (type == "int") store(static_cast<int32_t>(v));
  if (type == "uint") store(static_cast<uint32_t>(v));
  ASSERT_GT(n, 0u) << type;
  if ((enc == Enc::kBig) == (std::endian::native == std::endian::little)) std::reverse(b, b + n);
  s.append(b, n);
}

// A PLY with everything a reader must cope with: coordinates in odd order and mixed types,
// extra scalar and list properties, an element between vertices and faces, `vertex_index`
// with ushort counts and uint indices, and a CRLF header.
std::string exotic_ply(const TriMesh& m, Enc enc, bool crlf = false) {
  const char* eol = crlf ? "\r\n" : "\n";
  std::string s = fmt::format(
      "ply{0}format {1} 1.0{0}comment exotic layout{0}obj_info none{0}element vertex {2}{0}"
      "property int flags{0}property list uchar float uv{0}property float z{0}"
      "property double x{0}property uchar red{0}property uchar green{0}property uchar blue{0}"
      "property float y{0}property uchar alpha{0}element edge 2{0}property int vertex1{0}"
      "property int vertex2{0}element face {3}{0}property uchar material{0}"
      "property list ushort uint vertex_index{0}property list uchar int other{0}end_header{0}",
      eol,
      enc == Enc::kAscii    ? "ascii"
      : enc == Enc::kLittle ? "binary_little_endian"
                            : "binary_big_endian",
      m.vertex_count(), m.face_count());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Vec3d& p = m.positions[i];
    put_value(s, enc, "int", -static_cast<double>(i));
    put_value(s, enc, "uchar", 2);
    put_value(s, enc, "float", 0.25);
    put_value(s, enc, "float", 0.5);
    put_value(s, enc, "float", p.z);
    put_value(s, enc, "double", p.x);
    put_value(s, enc, "uchar", m.colors[i].r);
    put_value(s, enc, "uchar", m.colors[i].g);
    put_value(s, enc, "uchar", m.colors[i].b);
    put_value(s, enc, "float", p.y);
    put_value(s, enc, "uchar", 255);
    if (enc == Enc::kAscii) s += "\n";
  }
  for (int e = 0; e < 2; ++e) {
    put_value(s, enc, "int", e);
    put_value(s, enc, "int", e + 1);
    if (enc == Enc::kAscii) s += "\n";
  }
  for (const Tri& t : m.triangles) {
    put_value(s, enc, "uchar", 7);
    put_value(s, enc, "ushort", 3);
    for (uint32_t v : t) put_value(s, enc, "uint", v);
    put_value(s, enc, "uchar", 1);
    put_value(s, enc, "int", 42);
    if (enc == Enc::kAscii) s += "\n";
  }
  return s;
}

TriMesh colored_float_mesh() {
  TriMesh m = float_mesh();
  m.colors.resize(m.positions.size());
  for (size_t i = 0; i < m.colors.size(); ++i) {
    m.colors[i] = {static_cast<uint8_t>(i), static_cast<uint8_t>(3 * i), 200};
  }
  return m;
}

const char kTinyOff[] = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(MeshIoRoundTrip, PlyBinaryExact) {
  for (bool colors : {false, true}) {
    const TriMesh m = awkward_mesh(colors);
    const std::string path = temp_dir() + "/m.ply";
    ASSERT_TRUE(write_mesh(path, m).ok());
    EXPECT_NE(slurp(path).find("format binary_little_endian 1.0"), std::string::npos);
    auto r = read_mesh(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    expect_same_mesh(m, *r);
  }
}

TEST(MeshIoRoundTrip, PlyAsciiExact) {
  for (bool colors : {false, true}) {
    const TriMesh m = awkward_mesh(colors);
    const std::string path = temp_dir() + "/m.ply";
    ASSERT_TRUE(write_mesh(path, m, {PlyEncoding::kAscii, true}).ok());
    EXPECT_NE(slurp(path).find("format ascii 1.0"), std::string::npos);
    auto r = read_mesh(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    expect_same_mesh(m, *r);
  }
}

TEST(MeshIoRoundTrip, ObjExact) {
  for (bool colors : {false, true}) {
    const TriMesh m = awkward_mesh(colors);
    const std::string path = temp_dir() + "/m.obj";
    ASSERT_TRUE(write_mesh(path, m).ok());
    auto r = read_mesh(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    expect_same_mesh(m, *r);
  }
}

TEST(MeshIoRoundTrip, WriteColorsFalseDropsColours) {
  const TriMesh m = awkward_mesh(true);
  for (const char* ext : {"ply", "obj"}) {
    const std::string path = temp_dir() + "/m." + ext;
    ASSERT_TRUE(write_mesh(path, m, {PlyEncoding::kBinary, false}).ok());
    auto r = read_mesh(path);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r->colors.empty()) << ext;
    EXPECT_EQ(r->positions, m.positions);
  }
}

TEST(MeshIoRoundTrip, OffExact) {
  for (bool colors : {false, true}) {
    const TriMesh m = awkward_mesh(colors);
    auto r = read_bytes("m.off", off_text(m, colors));
    ASSERT_TRUE(r.ok()) << r.error().message;
    expect_same_mesh(m, *r);
  }
}

TEST(MeshIoRoundTrip, StlAsciiAndBinary) {
  const TriMesh m = float_mesh();
  auto a = read_bytes("m.stl", stl_ascii(m));
  ASSERT_TRUE(a.ok()) << a.error().message;
  expect_same_soup(m, *a);
  auto b = read_bytes("b.stl", stl_binary(m));
  ASSERT_TRUE(b.ok()) << b.error().message;
  expect_same_soup(m, *b);
  // A binary file whose 80-byte header starts with "solid" is still binary.
  auto c = read_bytes("c.stl", stl_binary(m, "solid but binary"));
  ASSERT_TRUE(c.ok()) << c.error().message;
  expect_same_soup(m, *c);
}

TEST(MeshIoRoundTrip, PlyExoticLayoutInEveryEncoding) {
  const TriMesh m = colored_float_mesh();
  for (Enc enc : {Enc::kAscii, Enc::kLittle, Enc::kBig}) {
    for (bool crlf : {false, true}) {
      auto r = read_bytes("m.ply", exotic_ply(m, enc, crlf));
      ASSERT_TRUE(r.ok()) << r.error().message;
      expect_same_mesh(m, *r);
    }
  }
}

TEST(MeshIoRoundTrip, ExtensionIsCaseInsensitive) {
  const TriMesh m = shapes::octahedron();
  const std::string dir = temp_dir();
  ASSERT_TRUE(write_mesh(dir + "/UPPER.PLY", m).ok());
  auto r = read_mesh(dir + "/UPPER.PLY");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->triangles, m.triangles);
  auto o = read_bytes("tiny.Off", kTinyOff);
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_EQ(o->face_count(), 1u);
}

TEST(MeshIoRoundTrip, LargeBinaryPlyIsFast) {
  const TriMesh m = shapes::torus(300, 300);
  const std::string path = temp_dir() + "/big.ply";
  ASSERT_TRUE(write_mesh(path, m).ok());
  const auto t0 = std::chrono::steady_clock::now();
  auto r = read_mesh(path);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->face_count(), 180000u);
  EXPECT_LT(s, 1.0);  // generous: ~0.02 s in Release; this catches an accidental quadratic path
}

// ---------------------------------------------------------------------------------------------
// Format details

TEST(MeshIoPly, ColoursAsFloatsAndVertexIndexName) {
  auto r = read_bytes("c.ply",
                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float "
                      "y\nproperty float z\nproperty float red\nproperty float green\nproperty "
                      "float blue\nelement face 1\nproperty list char short vertex_index\n"
                      "end_header\n0 0 0 1 0 0.5\n1 0 0 0 1 0\n0 1 0 0 0 1\n3 2 1 0\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->colors.size(), 3u);
  EXPECT_EQ(r->colors[0], (Rgb8{255, 0, 128}));
  EXPECT_EQ(r->triangles[0], (Tri{2, 1, 0}));
}

TEST(MeshIoPly, VerticesAfterFaces) {
  auto r = read_bytes("c.ply",
                      "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int "
                      "vertex_indices\nelement vertex 3\nproperty double x\nproperty double y\n"
                      "property double z\nend_header\n3 0 1 2\n0 0 0\n1 0 0\n0 1 0\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->positions[1], (Vec3d{1, 0, 0}));
}

TEST(MeshIoPly, MissingCoordinateOrFaceList) {
  expect_error(read_bytes("a.ply",
                          "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty "
                          "float y\nelement face 0\nproperty list uchar int vertex_indices\n"
                          "end_header\n0 0\n"),
               ErrorCode::kParse, "no property z");
  expect_error(read_bytes("b.ply",
                          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty "
                          "float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"),
               ErrorCode::kInvalidMesh, "no faces");
  expect_error(read_bytes("c.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
               ErrorCode::kUnsupported, "binary_middle_endian");
  expect_error(read_bytes("d.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\n"),
               ErrorCode::kParse, "header line 4");
}

TEST(MeshIoObj, FaceFormsNegativeIndicesColoursAndComments) {
  auto r = read_bytes("m.obj",
                      "# comment\nmtllib x.mtl\no thing\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\n"
                      "v 0 1 0 0 0 1\nv 1 1 0 1 1 1\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
                      "g group\nusemtl m\ns off\nf 1/1 2/2 3/3\nf 2//1 4//1 3//1 # comment\n"
                      "f -4/1/1 -3/2/1 -1/3/1\r\nl 1 2\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->face_count(), 3u);
  EXPECT_EQ(r->triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(r->triangles[1], (Tri{1, 3, 2}));
  EXPECT_EQ(r->triangles[2], (Tri{0, 1, 3}));
  ASSERT_EQ(r->colors.size(), 4u);
  EXPECT_EQ(r->colors[1], (Rgb8{0, 255, 0}));
}

TEST(MeshIoObj, PartialColoursAreDroppedAndWeightIsNotAColour) {
  auto r = read_bytes("m.obj", "v 0 0 0 1 0 0\nv 1 0 0 0.5\nv 0 1 0\nf 1 2 3\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->colors.empty());
  EXPECT_EQ(r->positions[1], (Vec3d{1, 0, 0}));
}

TEST(MeshIoObj, BadIndices) {
  expect_error(read_bytes("a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n"), ErrorCode::kInvalidMesh,
               "index 0");
  expect_error(read_bytes("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n"),
               ErrorCode::kInvalidMesh, "face 0 references vertex -4 but only 3 vertices");
  expect_error(read_bytes("c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), ErrorCode::kInvalidMesh,
               "face 0 references vertex 9 (1-based) but the mesh has 3");
  expect_error(read_bytes("d.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"), ErrorCode::kParse,
               "line 4: bad face index 'x'");
  expect_error(read_bytes("e.obj", "v 0 0\nf 1 1 1\n"), ErrorCode::kParse, "line 1");
}

TEST(MeshIoOff, CommentsCountsOnHeaderLineNormalsAndColours) {
  auto r = read_bytes("m.off",
                      "# leading comment\nOFF 3 1\n0 0 0 # c\n1 0 0\n\n# gap\n0 1 0\n"
                      "3 0 1 2 255 0 0\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->vertex_count(), 3u);
  EXPECT_TRUE(r->colors.empty());
  auto c = read_bytes("c.off",
                      "NCOFF\n3 1 0\n0 0 0 0 0 1 1.0 0.0 0.5 1\n1 0 0 0 0 1 0 1 0 1\n"
                      "0 1 0 0 0 1 0 0 1 1\n3 0 1 2\n");
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_EQ(c->colors.size(), 3u);
  EXPECT_EQ(c->colors[0], (Rgb8{255, 0, 128}));
  EXPECT_EQ(c->positions[1], (Vec3d{1, 0, 0}));
  // COFF with a vertex lacking its colour: colours are optional, the mesh still loads.
  auto d = read_bytes("d.off", "COFF\n3 1 0\n0 0 0 1 2 3\n1 0 0\n0 1 0 4 5 6\n3 0 1 2\n");
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_TRUE(d->colors.empty());
}

TEST(MeshIoOff, UnsupportedVariants) {
  expect_error(read_bytes("a.off", "OFF BINARY\n"), ErrorCode::kUnsupported, "binary OFF");
  expect_error(read_bytes("b.off", "4OFF\n1 0 0\n"), ErrorCode::kUnsupported, "4OFF");
  expect_error(read_bytes("c.off", "PLY\n"), ErrorCode::kParse, "not an OFF file");
}

TEST(MeshIoStl, WeldsSharedCornersAndReadsSeveralSolids) {
  const TriMesh cube = shapes::cube();
  std::string two = stl_ascii(cube);
  const auto half = two.find("  facet", two.size() / 2);
  two.insert(half, "endsolid a\nsolid b\n");
  auto r = read_bytes("c.stl", two);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->vertex_count(), 8u);
  EXPECT_EQ(r->face_count(), 12u);
  expect_error(read_bytes("q.stl",
                          "solid q\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                          "vertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n"),
               ErrorCode::kInvalidMesh, "1 polygon face");
  expect_error(read_bytes("u.stl", "solid q\nfacet normal 0 0 1\nouter loop\nbanana\n"),
               ErrorCode::kParse, "line 4: unexpected 'banana'");
}

// ---------------------------------------------------------------------------------------------
// Sample meshes

TEST(MeshIoSamples, CgalOffMeshes) {
  const std::map<std::string, std::pair<size_t, size_t>> expected = {
      {"armadillo.off", {26002, 52000}}, {"bunny00.off", {37706, 75408}},
      {"lion-head.off", {8356, 16674}},  {"elephant.off", {2775, 5558}},
      {"fandisk.off", {6475, 12946}},    {"camel.off", {9770, 19536}}};
  for (const auto& [name, counts] : expected) {
    auto r = read_mesh(testing::sample_mesh(name));
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->vertex_count(), counts.first) << name;
    EXPECT_EQ(r->face_count(), counts.second) << name;
    const FaceDefects d = find_face_defects(*r);
    EXPECT_EQ(d.degenerate_faces, 0u) << name;
    EXPECT_EQ(d.duplicate_faces, 0u) << name;
  }
}

TEST(MeshIoSamples, CgalPlyStlAndColouredOff) {
  auto tetra = read_mesh(testing::sample_mesh("colored_tetra.ply"));
  ASSERT_TRUE(tetra.ok()) << tetra.error().message;
  EXPECT_EQ(tetra->vertex_count(), 4u);
  EXPECT_EQ(tetra->face_count(), 4u);
  ASSERT_EQ(tetra->colors.size(), 4u);
  EXPECT_EQ(tetra->colors[2], (Rgb8{128, 0, 255}));
  EXPECT_EQ(tetra->positions[3], (Vec3d{1, 0, 0}));

  auto sphere = read_mesh(testing::sample_mesh("sphere.ply"));
  ASSERT_TRUE(sphere.ok()) << sphere.error().message;
  EXPECT_EQ(sphere->vertex_count(), 162u);
  EXPECT_EQ(sphere->face_count(), 320u);

  // The STL sphere is a closed genus-0 soup: welding must give V = F / 2 + 2.
  auto stl = read_mesh(testing::sample_mesh("sphere.stl"));
  ASSERT_TRUE(stl.ok()) << stl.error().message;
  EXPECT_EQ(stl->vertex_count(), stl->face_count() / 2 + 2);

  auto pig = read_mesh(testing::sample_mesh("pig.stl"));
  ASSERT_TRUE(pig.ok()) << pig.error().message;
  const std::string bytes = slurp(testing::sample_mesh("pig.stl"));
  uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  EXPECT_EQ(pig->face_count(), n);

  // A COFF sample with one pentagon among its faces.
  expect_error(read_mesh(testing::sample_mesh("mesh_with_colors.off")), ErrorCode::kInvalidMesh,
               "1 polygon face (first: face 3 with 5 vertices)");
  expect_error(read_mesh(testing::sample_mesh("cube_quad.off")), ErrorCode::kInvalidMesh,
               "6 polygon faces");
  expect_error(read_mesh(testing::sample_mesh("b9.ply")), ErrorCode::kInvalidMesh, "no faces");
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(MeshIoBad, EmptyFileInEveryFormat) {
  for (const char* name : {"e.ply", "e.obj", "e.off", "e.stl"}) {
    expect_error(read_bytes(name, ""), ErrorCode::kParse, "empty file");
  }
}

TEST(MeshIoBad, MissingFileAndUnknownExtension) {
  expect_error(read_mesh(temp_dir() + "/nothing.ply"), ErrorCode::kIo, "cannot open");
  expect_error(read_bytes("m.xyz", kTinyOff), ErrorCode::kUnsupported,
               "unknown mesh format '.xyz'");
  expect_error(read_bytes("noext", kTinyOff), ErrorCode::kUnsupported, "no file extension");
  const Status w = write_mesh(temp_dir() + "/m.off", shapes::tetrahedron());
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, ErrorCode::kUnsupported);
}

TEST(MeshIoBad, EveryPrefixOfABinaryPlyIsRejected) {
  TriMesh m = shapes::tetrahedron();
  m.colors.assign(m.positions.size(), Rgb8{1, 2, 3});
  const std::string path = temp_dir() + "/full.ply";
  ASSERT_TRUE(write_mesh(path, m).ok());
  const std::string full = slurp(path);
  ASSERT_TRUE(read_mesh(path).ok());
  const size_t header_end = full.find("end_header\n") + 11;
  const std::string prefix_path = temp_dir() + "/prefix.ply";
  for (size_t len = 0; len < full.size(); ++len) {
    write_bytes(prefix_path, std::string_view(full).substr(0, len));
    auto r = read_mesh(prefix_path);
    ASSERT_FALSE(r.ok()) << "prefix of " << len << " bytes was accepted";
    expect_sane(r, prefix_path);
    if (len == 0) {
      EXPECT_NE(r.error().message.find("empty file"), std::string::npos);
    } else if (len >= 3) {
      EXPECT_NE(r.error().message.find("truncated"), std::string::npos)
          << len << ": " << r.error().message;
    }
    if (len >= header_end) {
      EXPECT_EQ(r.error().code, ErrorCode::kParse);
    }
  }
}

TEST(MeshIoBad, EveryPrefixOfOtherFormatsIsHandled) {
  const TriMesh m = shapes::tetrahedron();
  const std::string stl = stl_binary(m);
  for (size_t len = 1; len < stl.size(); ++len) {
    auto r = read_bytes("p.stl", std::string_view(stl).substr(0, len));
    ASSERT_FALSE(r.ok()) << len;
    EXPECT_NE(r.error().message.find("truncated"), std::string::npos) << r.error().message;
  }
  // Text formats may legitimately parse a prefix that cuts the last number short; they must
  // not crash, and a prefix missing whole faces must be rejected.
  const std::string dir = temp_dir();
  ASSERT_TRUE(write_mesh(dir + "/m.obj", m).ok());
  ASSERT_TRUE(write_mesh(dir + "/m.ply", m, {PlyEncoding::kAscii, true}).ok());
  for (const std::string& text :
       {off_text(m, false), slurp(dir + "/m.obj"), slurp(dir + "/m.ply"), stl_ascii(m)}) {
    const std::string ext = text.rfind("ply", 0) == 0     ? "ply"
                            : text.rfind("OFF", 0) == 0   ? "off"
                            : text.rfind("solid", 0) == 0 ? "stl"
                                                          : "obj";
    const size_t last_face =
        ext == "stl" ? text.rfind("facet normal") : text.rfind('\n', text.size() - 2);
    for (size_t len = 1; len < text.size(); ++len) {
      const std::string path = dir + "/p." + ext;
      write_bytes(path, std::string_view(text).substr(0, len));
      auto r = read_mesh(path);
      expect_sane(r, path);
      if (ext != "obj" && len <= last_face) {
        EXPECT_FALSE(r.ok()) << ext << " prefix " << len;
      }
      if (ext == "obj" && r.ok()) {
        EXPECT_LE(r->face_count(), m.face_count());
      }
    }
  }
}

TEST(MeshIoBad, NonFiniteCoordinates) {
  expect_error(read_bytes("a.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
               ErrorCode::kInvalidMesh, "non-finite coordinate at vertex 1");
  expect_error(read_bytes("b.obj", "v 0 0 0\nv 1 0 0\nv 0 1 -inf\nf 1 2 3\n"),
               ErrorCode::kInvalidMesh, "non-finite coordinate at vertex 2");
  expect_error(read_bytes("c.off", "OFF\n3 1 0\n0 0 0\n1 1e999 0\n0 1 0\n3 0 1 2\n"),
               ErrorCode::kInvalidMesh, "non-finite coordinate at vertex 1");
  expect_error(read_bytes("d.ply",
                          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty "
                          "float y\nproperty float z\nelement face 1\nproperty list uchar int "
                          "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 NaN 0\n3 0 1 2\n"),
               ErrorCode::kInvalidMesh, "non-finite coordinate at vertex 2");
  TriMesh m = shapes::tetrahedron();
  const std::string path = temp_dir() + "/e.ply";
  ASSERT_TRUE(write_mesh(path, m).ok());
  std::string bytes = slurp(path);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(bytes.data() + bytes.find("end_header\n") + 11 + 24 * 3 + 8, &nan, 8);
  expect_error(read_bytes("e.ply", bytes), ErrorCode::kInvalidMesh,
               "non-finite coordinate at vertex 3");
  TriMesh s = float_mesh();
  s.positions[s.triangles[5][1]].y = std::numeric_limits<double>::infinity();
  expect_error(read_bytes("f.stl", stl_binary(s)), ErrorCode::kInvalidMesh,
               "non-finite coordinate at vertex 1 of facet 5");
  // Denormal underflow is a valid finite number, not an error.
  auto tiny = read_bytes("g.off", "OFF\n3 1 0\n0 0 1e-320\n1 0 0\n0 1 0\n3 0 1 2\n");
  ASSERT_TRUE(tiny.ok()) << tiny.error().message;
  EXPECT_GT(tiny->positions[0].z, 0.0);
}

TEST(MeshIoBad, IndexOutOfRange) {
  expect_error(read_bytes("a.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
               ErrorCode::kInvalidMesh, "face 0 references vertex 3 but the mesh has 3 vertices");
  expect_error(read_bytes("b.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 -1 2\n"),
               ErrorCode::kInvalidMesh, "face 1 references vertex -1");
  TriMesh m = shapes::tetrahedron();
  m.triangles[2][1] = 7;
  for (Enc enc : {Enc::kAscii, Enc::kBig}) {
    m.colors.assign(m.positions.size(), Rgb8{});
    expect_error(read_bytes("c.ply", exotic_ply(m, enc)), ErrorCode::kInvalidMesh,
                 "face 2 references vertex 7 but the mesh has 4 vertices");
  }
}

TEST(MeshIoBad, PolygonFacesAreRejectedWithACount) {
  auto r = read_bytes("q.off",
                      "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 0\n4 0 1 2 3\n3 1 4 2\n"
                      "5 0 1 4 2 3\n");
  expect_error(r, ErrorCode::kInvalidMesh, "2 polygon faces (first: face 0 with 4 vertices)");
  expect_error(r, ErrorCode::kInvalidMesh, "triangulate");
  expect_error(read_bytes("q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"),
               ErrorCode::kInvalidMesh, "1 polygon face");
  expect_error(read_bytes("q.ply",
                          "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty "
                          "float y\nproperty float z\nelement face 2\nproperty list uchar int "
                          "vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n"
                          "4 0 1 2 3\n"),
               ErrorCode::kInvalidMesh, "1 polygon face (first: face 1");
  expect_error(read_bytes("l.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
               ErrorCode::kInvalidMesh, "face 0 has only 2 vertices");
}

TEST(MeshIoBad, AbsurdHeaderCountsFailFastBeforeAllocating) {
  const std::string tail =
      "property double x\nproperty double y\nproperty double z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const auto t0 = std::chrono::steady_clock::now();
  expect_error(read_bytes("a.ply",
                          "ply\nformat binary_little_endian 1.0\nelement vertex "
                          "999999999999\n" +
                              tail + std::string(64, '\0')),
               ErrorCode::kLimit, "999999999999 vertices");
  // Below the limit but far more than the file holds: 2.4 GB of vertices in a 200-byte file.
  expect_error(read_bytes("b.ply",
                          "ply\nformat binary_big_endian 1.0\nelement vertex "
                          "100000000\n" +
                              tail + std::string(64, '\0')),
               ErrorCode::kParse, "truncated");
  expect_error(
      read_bytes("c.ply", "ply\nformat ascii 1.0\nelement vertex 100000000\n" + tail + "0 0 0\n"),
      ErrorCode::kParse, "100000000 vertices");
  expect_error(read_bytes("d.ply",
                          "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                          "property double x\nproperty double y\nproperty double z\n"
                          "element face 1000000000\nproperty list uchar int vertex_indices\n"
                          "element junk 18446744073709551615\nproperty uchar j\nend_header\n"),
               ErrorCode::kParse, "truncated");
  expect_error(read_bytes("e.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999999999999\n"),
               ErrorCode::kParse, "header line 3");
  expect_error(read_bytes("f.off", "OFF\n999999999999 1 0\n0 0 0\n"), ErrorCode::kLimit,
               "999999999999 vertices");
  expect_error(read_bytes("g.off", "OFF\n3 1000000000 0\n0 0 0\n"), ErrorCode::kParse,
               "1000000000 faces");
  std::string stl = stl_binary(shapes::tetrahedron());
  const uint32_t huge = 0xFFFFFFFFu;
  std::memcpy(stl.data() + 80, &huge, 4);
  expect_error(read_bytes("h.stl", stl), ErrorCode::kLimit, "4294967295 facets");
  const uint32_t big = 50000000;
  std::memcpy(stl.data() + 80, &big, 4);
  expect_error(read_bytes("i.stl", stl), ErrorCode::kParse, "truncated");
  // A huge list length inside the data must not be trusted either.
  expect_error(read_bytes("j.ply",
                          "ply\nformat binary_little_endian 1.0\nelement vertex 0\n"
                          "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                          "property list uint int vertex_indices\nend_header\n\xff\xff\xff\x7f" +
                              std::string(16, '\0')),
               ErrorCode::kParse, "truncated");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 1.0);
}

TEST(MeshIoBad, GarbageBytes) {
  std::mt19937 rng(1234);
  const std::string dir = temp_dir();
  for (int trial = 0; trial < 40; ++trial) {
    std::string bytes(1 + rng() % 3000, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    for (const char* ext : {"ply", "obj", "off", "stl"}) {
      const std::string path = dir + "/g." + ext;
      write_bytes(path, bytes);
      auto r = read_mesh(path);
      EXPECT_FALSE(r.ok()) << ext << " accepted garbage";
      expect_sane(r, path);
    }
    // Garbage behind a valid header.
    const std::string path = dir + "/h.ply";
    write_bytes(path,
                "ply\nformat binary_little_endian 1.0\nelement vertex 20\nproperty float x\n"
                "property float y\nproperty float z\nelement face 10\nproperty list uchar int "
                "vertex_indices\nend_header\n" +
                    bytes);
    expect_sane(read_mesh(path), path);
  }
}

// Random byte mutations of valid files: whatever comes out must be a valid mesh or an error.
TEST(MeshIoBad, MutatedFilesNeverCrash) {
  TriMesh m = shapes::octahedron();
  m.colors.assign(m.positions.size(), Rgb8{10, 20, 30});
  const std::string dir = temp_dir();
  std::vector<std::pair<std::string, std::string>> files;
  ASSERT_TRUE(write_mesh(dir + "/m.ply", m).ok());
  files.push_back({"ply", slurp(dir + "/m.ply")});
  ASSERT_TRUE(write_mesh(dir + "/m.ply", m, {PlyEncoding::kAscii, true}).ok());
  files.push_back({"ply", slurp(dir + "/m.ply")});
  files.push_back({"ply", exotic_ply(m, Enc::kBig)});
  ASSERT_TRUE(write_mesh(dir + "/m.obj", m).ok());
  files.push_back({"obj", slurp(dir + "/m.obj")});
  files.push_back({"off", off_text(m, true)});
  files.push_back({"stl", stl_binary(m)});
  files.push_back({"stl", stl_ascii(m)});
  std::mt19937 rng(99);
  const char interesting[] = {'\0', '\n', ' ', '-', '9', '3', '\xff', 'e', '.', '/', '#'};
  for (const auto& [ext, original] : files) {
    const std::string path = dir + "/mut." + ext;
    for (int trial = 0; trial < 300; ++trial) {
      std::string bytes = original;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits; ++e) {
        const size_t at = rng() % bytes.size();
        switch (rng() % 3) {
          case 0:
            bytes[at] = interesting[rng() % sizeof(interesting)];
            break;
          case 1:
            bytes[at] = static_cast<char>(rng());
            break;
          default:
            bytes.erase(at, 1 + rng() % 8);
            break;
        }
        if (bytes.empty()) bytes.push_back('x');
      }
      write_bytes(path, bytes);
      expect_sane(read_mesh(path), path);
    }
  }
  // Polygons with the triangulation on (CGAL then sees whatever the mutations leave).
  const std::string quads =
      "OFF\n8 6 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
      "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
  const std::string path = dir + "/mut.off";
  for (int trial = 0; trial < 500; ++trial) {
    std::string bytes = quads;
    for (int e = 1 + static_cast<int>(rng() % 3); e > 0 && !bytes.empty(); --e)
      bytes[rng() % bytes.size()] = interesting[rng() % sizeof(interesting)];
    write_bytes(path, bytes);
    expect_sane(read_mesh(path, {.triangulate_polygons = true}), path);
  }
}

// ---------------------------------------------------------------------------------------------
// Writing

TEST(MeshIoWrite, FailedWriteLeavesTheTargetUntouched) {
  const std::string dir = temp_dir();
  // A name of 250 bytes is valid, but its temporary sibling (".<name>.tmpXXXXXXXX") is not:
  // the write itself fails after the mesh was encoded.
  const std::string target = dir + "/" + std::string(246, 'a') + ".ply";
  write_bytes(target, "original content");
  const Status s = write_mesh(target, shapes::sphere(1));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_EQ(slurp(target), "original content");
  // An invalid mesh is refused before anything is written.
  TriMesh bad = shapes::tetrahedron();
  bad.triangles[0][0] = 99;
  const std::string target2 = dir + "/m.obj";
  write_bytes(target2, "keep me");
  const Status s2 = write_mesh(target2, bad);
  ASSERT_FALSE(s2.ok());
  EXPECT_EQ(s2.error().code, ErrorCode::kInvalidMesh);
  EXPECT_EQ(slurp(target2), "keep me");
  // Neither left a temporary file behind.
  size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2u);
}

TEST(MeshIoWrite, ReplacesAnExistingFile) {
  const std::string path = temp_dir() + "/m.ply";
  write_bytes(path, "old");
  ASSERT_TRUE(write_mesh(path, shapes::cube()).ok());
  auto r = read_mesh(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->face_count(), 12u);
}

TEST(MeshIoWrite, ObjColourFormat) {
  TriMesh m = shapes::tetrahedron();
  m.colors.assign(4, Rgb8{255, 0, 51});
  const std::string path = temp_dir() + "/m.obj";
  ASSERT_TRUE(write_mesh(path, m).ok());
  const std::string text = slurp(path);
  EXPECT_NE(text.find(" 1 0 0.2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nf 1 "), std::string::npos) << text;
}

// ---------------------------------------------------------------------------------------------
// Checks

TEST(MeshIoChecks, CheckMeshArrays) {
  TriMesh m = shapes::tetrahedron();
  EXPECT_TRUE(check_mesh_arrays(m, "t").ok());
  TriMesh a = m;
  a.positions[2].y = std::nan("");
  Status s = check_mesh_arrays(a, "name");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidMesh);
  EXPECT_EQ(s.error().message.rfind("name: non-finite coordinate at vertex 2", 0), 0u)
      << s.error().message;
  TriMesh b = m;
  b.triangles[3][2] = 4;
  s = check_mesh_arrays(b, "name");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "name: face 3 references vertex 4 but the mesh has 4 vertices");
  TriMesh c = m;
  c.colors = std::vector<Rgb8>(3, Rgb8{1, 2, 3});
  s = check_mesh_arrays(c, "name");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidMesh);
}

TEST(MeshIoChecks, FindFaceDefects) {
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},    {2, 0, 0},
                 {0, 0, 0}, {5, 5, 5}, {1e-8, 0, 0}, {0, 1e-8, 0}};
  m.triangles = {
      {0, 1, 2},  // fine
      {1, 2, 0},  // duplicate: rotation
      {2, 1, 0},  // duplicate: flipped
      {0, 1, 3},  // zero area: collinear
      {0, 4, 1},  // zero area: 0 and 4 coincide
      {2, 2, 1},  // degenerate
      {0, 6, 7},  // tiny but below 1e-12 of the bbox diagonal squared
  };
  // Vertex 5 is unreferenced.
  FaceDefects d = find_face_defects(m);
  EXPECT_EQ(d.degenerate_faces, 1u);
  EXPECT_EQ(d.duplicate_faces, 2u);
  EXPECT_EQ(d.zero_area_faces, 3u);
  EXPECT_EQ(d.unreferenced_vertices, 1u);

  const FaceDefects clean = find_face_defects(shapes::sphere(3));
  EXPECT_EQ(clean.degenerate_faces + clean.duplicate_faces + clean.zero_area_faces +
                clean.unreferenced_vertices,
            0u);
  // A small but real triangle is not zero-area.
  TriMesh small;
  small.positions = {{0, 0, 0}, {1e-3, 0, 0}, {0, 1e-3, 0}, {1, 1, 1}};
  small.triangles = {{0, 1, 2}, {0, 1, 3}};
  EXPECT_EQ(find_face_defects(small).zero_area_faces, 0u);
}

}  // namespace
}  // namespace srwave
