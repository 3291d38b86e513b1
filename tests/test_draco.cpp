// The Draco wrapper: round trips within the quantisation bound, what each method preserves,
// input validation, and decoding of truncated, corrupted and garbage streams.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "srwave/draco_mesh.h"
#include "srwave/shapes.h"

namespace srwave {
namespace {

// The bound of the header: half a quantisation step of the largest box side, plus float32
// rounding of the coordinates and of Draco's arithmetic.
double quantisation_bound(const TriMesh& mesh, int bits) {
  const BoundingBox box = bounding_box(mesh.positions);
  double side = 0, magnitude = 0;
  for (int c = 0; c < 3; ++c) {
    side = std::max(side, box.max[c] - box.min[c]);
    magnitude = std::max({magnitude, std::abs(box.min[c]), std::abs(box.max[c])});
  }
  if (side == 0) side = 1;  // Draco's range when all points coincide
  return side / (2.0 * ((1 << bits) - 1)) + 4 * FLT_EPSILON * (magnitude + side);
}

double max_coordinate_error(const Vec3d& a, const Vec3d& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

// Indices in range and finite positions: what every successful decode must give.
void expect_valid(const TriMesh& m) {
  EXPECT_FALSE(m.triangles.empty());
  for (const Tri& t : m.triangles)
    for (uint32_t v : t) ASSERT_LT(v, m.vertex_count());
  for (const Vec3d& p : m.positions)
    ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
}

// A face with its smallest index first, orientation kept.
Tri canonical(Tri t) {
  std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  return t;
}

TriMesh encode_decode(const TriMesh& mesh, const DracoOptions& options, size_t* size = nullptr) {
  Result<std::vector<uint8_t>> bytes = draco_encode(mesh, options);
  EXPECT_TRUE(bytes.ok()) << bytes.error().message;
  if (!bytes) return {};
  if (size) *size = bytes->size();
  Result<TriMesh> decoded = draco_decode(*bytes);
  EXPECT_TRUE(decoded.ok()) << decoded.error().message;
  if (!decoded) return {};
  expect_valid(*decoded);
  EXPECT_TRUE(decoded->colors.empty());
  return std::move(decoded).value();
}

struct Named {
  const char* name;
  TriMesh mesh;
};
std::vector<Named> round_trip_meshes() {
  return {{"sphere", shapes::sphere(3)}, {"torus", shapes::torus(32, 16, 2.0, 0.5)}};
}

TEST(Draco, EdgebreakerRoundTripWithinQuantisationBound) {
  for (const auto& [name, mesh] : round_trip_meshes()) {
    double last_error = std::numeric_limits<double>::infinity();
    size_t last_size = 0;
    for (int bits : {8, 11, 14}) {
      SCOPED_TRACE(::testing::Message() << name << ", " << bits << " bits");
      size_t size = 0;
      const TriMesh out = encode_decode(mesh, {.position_bits = bits}, &size);
      ASSERT_EQ(out.face_count(), mesh.face_count());
      ASSERT_EQ(out.vertex_count(), mesh.vertex_count());
      // Edgebreaker renumbers: match each decoded vertex to its nearest input vertex. The
      // vertices are far apart compared to the step, so the match must be a bijection.
      std::vector<uint32_t> to_input(out.vertex_count());
      std::vector<bool> used(mesh.vertex_count(), false);
      double error = 0;
      for (size_t i = 0; i < out.vertex_count(); ++i) {
        size_t best = 0;
        for (size_t j = 1; j < mesh.vertex_count(); ++j)
          if (max_coordinate_error(out.positions[i], mesh.positions[j]) <
              max_coordinate_error(out.positions[i], mesh.positions[best]))
            best = j;
        ASSERT_FALSE(used[best]) << "two decoded vertices near input vertex " << best;
        used[best] = true;
        to_input[i] = static_cast<uint32_t>(best);
        error = std::max(error, max_coordinate_error(out.positions[i], mesh.positions[best]));
      }
      EXPECT_LE(error, quantisation_bound(mesh, bits));
      // The faces, renumbered back, are the input faces with their orientation.
      std::vector<Tri> in_faces, out_faces;
      for (const Tri& t : mesh.triangles) in_faces.push_back(canonical(t));
      for (const Tri& t : out.triangles)
        out_faces.push_back(canonical({to_input[t[0]], to_input[t[1]], to_input[t[2]]}));
      std::sort(in_faces.begin(), in_faces.end());
      std::sort(out_faces.begin(), out_faces.end());
      EXPECT_EQ(out_faces, in_faces);
      EXPECT_LT(error, last_error);
      EXPECT_GT(size, last_size);
      last_error = error;
      last_size = size;
    }
  }
}

// A mesh whose vertex and face order is random, so that keeping it is no accident of a
// traversal order.
TriMesh shuffled(TriMesh mesh, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<uint32_t> perm(mesh.vertex_count());
  std::iota(perm.begin(), perm.end(), 0u);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<Vec3d> positions(mesh.vertex_count());
  for (size_t i = 0; i < perm.size(); ++i) positions[perm[i]] = mesh.positions[i];
  mesh.positions = positions;
  for (Tri& t : mesh.triangles)
    for (uint32_t& v : t) v = perm[v];
  std::shuffle(mesh.triangles.begin(), mesh.triangles.end(), rng);
  return mesh;
}

TEST(Draco, PreserveOrderKeepsVertexAndFaceOrder) {
  std::vector<Named> meshes = round_trip_meshes();
  meshes.push_back({"shuffled sphere", shuffled(shapes::sphere(3), 7)});
  // A grid: its compressed indices need the padding of the header's quirk.
  meshes.push_back({"grid", shapes::plane_grid(30, 30)});
  for (const auto& [name, mesh] : meshes) {
    double last_error = std::numeric_limits<double>::infinity();
    for (int bits : {8, 11, 14}) {
      SCOPED_TRACE(::testing::Message() << name << ", " << bits << " bits");
      const TriMesh out = encode_decode(mesh, {.position_bits = bits, .preserve_order = true});
      ASSERT_EQ(out.vertex_count(), mesh.vertex_count());
      EXPECT_EQ(out.triangles, mesh.triangles);
      double error = 0;
      for (size_t i = 0; i < mesh.vertex_count(); ++i)
        error = std::max(error, max_coordinate_error(out.positions[i], mesh.positions[i]));
      EXPECT_LE(error, quantisation_bound(mesh, bits));
      EXPECT_LT(error, last_error);
      last_error = error;
    }
  }
}

// High precision: the bound is then dominated by the float32 margin. (Not 30 bits: Draco's
// encoder time and memory grow as 2^bits, see the header.)
TEST(Draco, TwentyBitsRoundTrip) {
  const TriMesh mesh = shapes::torus(16, 8);
  const TriMesh out = encode_decode(mesh, {.position_bits = 20, .preserve_order = true});
  ASSERT_EQ(out.vertex_count(), mesh.vertex_count());
  for (size_t i = 0; i < mesh.vertex_count(); ++i)
    EXPECT_LE(max_coordinate_error(out.positions[i], mesh.positions[i]),
              quantisation_bound(mesh, 20));
  EXPECT_EQ(encode_decode(mesh, {.position_bits = 20}).vertex_count(), mesh.vertex_count());
}

TEST(Draco, AllSpeedsRoundTrip) {
  const TriMesh mesh = shapes::sphere(2);
  for (int speed = 0; speed <= 10; ++speed)
    for (bool order : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "speed " << speed << (order ? ", ordered" : ""));
      const TriMesh out = encode_decode(mesh, {.speed = speed, .preserve_order = order});
      EXPECT_EQ(out.vertex_count(), mesh.vertex_count());
      EXPECT_EQ(out.face_count(), mesh.face_count());
    }
}

TEST(Draco, CoincidentPointsAreNotMerged) {
  // Vertex 0 split into two copies at the same position, and a zero-area face of three
  // distinct, coincident vertices: both methods keep every vertex.
  TriMesh mesh = shapes::sphere(2);
  const Tri first = mesh.triangles[0];
  mesh.positions.push_back(mesh.positions[first[0]]);
  mesh.triangles[0][0] = static_cast<uint32_t>(mesh.vertex_count() - 1);
  const auto base = static_cast<uint32_t>(mesh.vertex_count());
  for (int k = 0; k < 3; ++k) mesh.positions.push_back({0.1, 0.2, 0.3});
  mesh.triangles.push_back({base, base + 1, base + 2});
  for (bool order : {false, true}) {
    const TriMesh out = encode_decode(mesh, {.preserve_order = order});
    EXPECT_EQ(out.vertex_count(), mesh.vertex_count()) << order;
    EXPECT_EQ(out.face_count(), mesh.face_count()) << order;
  }
}

TEST(Draco, ColoursAreNotCoded) {
  TriMesh mesh = shapes::octahedron();
  mesh.colors.assign(mesh.vertex_count(), Rgb8{10, 20, 30});
  EXPECT_EQ(encode_decode(mesh, {}).vertex_count(), mesh.vertex_count());  // colours dropped
}

TEST(Draco, AllPointsCoincident) {
  TriMesh mesh;
  mesh.positions = {{2, 3, 4}, {2, 3, 4}, {2, 3, 4}};
  mesh.triangles = {{0, 1, 2}};
  for (bool order : {false, true}) {
    const TriMesh out = encode_decode(mesh, {.preserve_order = order});
    ASSERT_EQ(out.vertex_count(), 3u);
    for (const Vec3d& p : out.positions)
      EXPECT_LE(max_coordinate_error(p, {2, 3, 4}), quantisation_bound(mesh, 14));
  }
}

// Pins what the header says Edgebreaker does to meshes that are not clean manifolds, and that
// the sequential method keeps them as they are.
TEST(Draco, WhatEachMethodPreservesOnDefectiveMeshes) {
  struct Case {
    const char* name;
    TriMesh mesh;
    int edgebreaker_vertex_delta, edgebreaker_face_delta;
  };
  std::vector<Case> cases;
  {
    TriMesh m = shapes::sphere(2);
    m.positions.push_back({5, 5, 5});  // unreferenced
    cases.push_back({"unreferenced vertex", m, -1, 0});
  }
  {
    TriMesh m = shapes::sphere(2);
    m.triangles.push_back({0, 0, 1});
    cases.push_back({"repeated-index face", m, 0, -1});
  }
  {
    TriMesh m = shapes::sphere(2);
    m.triangles.push_back(m.triangles[5]);
    cases.push_back({"duplicate face", m, 3, 0});
  }
  {
    TriMesh m = shapes::tetrahedron();  // a fin: edge (0, 1) gets a third face
    m.positions.push_back({5, 5, 5});
    m.triangles.push_back({0, 1, 4});
    cases.push_back({"edge of three faces", m, 2, 0});
  }
  {
    TriMesh m = shapes::tetrahedron();  // a second tetrahedron sharing vertex 0
    const TriMesh t = shapes::tetrahedron();
    for (size_t i = 1; i < t.positions.size(); ++i)
      m.positions.push_back(t.positions[i] + Vec3d{3, 0, 0});
    for (Tri f : t.triangles) {
      for (uint32_t& v : f) v = v == 0 ? 0 : v + 3;
      m.triangles.push_back(f);
    }
    cases.push_back({"bowtie vertex", m, 1, 0});
  }
  cases.push_back({"open cylinder", shapes::open_cylinder(12, 4), 0, 0});
  cases.push_back({"genus two", shapes::genus_two(), 0, 0});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const TriMesh eb = encode_decode(c.mesh, {});
    EXPECT_EQ(static_cast<int>(eb.vertex_count()),
              static_cast<int>(c.mesh.vertex_count()) + c.edgebreaker_vertex_delta);
    EXPECT_EQ(static_cast<int>(eb.face_count()),
              static_cast<int>(c.mesh.face_count()) + c.edgebreaker_face_delta);
    const TriMesh seq = encode_decode(c.mesh, {.preserve_order = true});
    EXPECT_EQ(seq.vertex_count(), c.mesh.vertex_count());
    EXPECT_EQ(seq.triangles, c.mesh.triangles);
  }
}

void expect_encode_error(const TriMesh& mesh, const DracoOptions& options, ErrorCode code) {
  Result<std::vector<uint8_t>> r = draco_encode(mesh, options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, code) << r.error().message;
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

TEST(Draco, EncodeRejectsInvalidInput) {
  const TriMesh good = shapes::icosahedron();
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -1e300}) {
    TriMesh m = good;
    m.positions[3].y = bad;
    expect_encode_error(m, {}, ErrorCode::kInvalidMesh);
  }
  TriMesh bad_index = good;
  bad_index.triangles[7][2] = static_cast<uint32_t>(good.vertex_count());
  expect_encode_error(bad_index, {}, ErrorCode::kInvalidMesh);
  expect_encode_error(TriMesh{}, {}, ErrorCode::kInvalidMesh);
  TriMesh no_faces = good;
  no_faces.triangles.clear();
  expect_encode_error(no_faces, {}, ErrorCode::kInvalidMesh);
  // Only degenerate faces: nothing for Edgebreaker to code (the sequential method keeps them).
  TriMesh degenerate;
  degenerate.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  degenerate.triangles = {{0, 0, 1}};
  expect_encode_error(degenerate, {}, ErrorCode::kInvalidMesh);
  EXPECT_EQ(encode_decode(degenerate, {.preserve_order = true}).triangles, degenerate.triangles);
  for (int bits : {0, 31, -3})
    expect_encode_error(good, {.position_bits = bits}, ErrorCode::kInvalidArgument);
  for (int speed : {-1, 11})
    expect_encode_error(good, {.speed = speed}, ErrorCode::kInvalidArgument);
}

// Decoding must return an error or a valid mesh, and never crash, throw or hang.
void expect_error_or_valid(std::span<const uint8_t> bytes) {
  Result<TriMesh> r = draco_decode(bytes);
  if (r.ok()) {
    expect_valid(*r);
  } else {
    EXPECT_TRUE(r.error().code == ErrorCode::kParse || r.error().code == ErrorCode::kCorrupt);
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
  }
}

std::vector<std::vector<uint8_t>> small_streams() {
  std::vector<std::vector<uint8_t>> out;
  for (const TriMesh& mesh : {shapes::icosahedron(), shapes::torus(12, 8)})
    for (bool order : {false, true})
      out.push_back(draco_encode(mesh, {.position_bits = 11, .preserve_order = order}).value());
  return out;
}

TEST(Draco, DecodeOfEveryPrefix) {
  for (const std::vector<uint8_t>& bytes : small_streams()) {
    for (size_t n = 0; n < bytes.size(); ++n) {
      SCOPED_TRACE(::testing::Message() << "prefix " << n << " of " << bytes.size());
      expect_error_or_valid(std::span(bytes.data(), n));
    }
  }
}

TEST(Draco, DecodeOfByteFlips) {
  std::mt19937 rng(12345);
  for (const std::vector<uint8_t>& bytes : small_streams()) {
    std::uniform_int_distribution<size_t> where(0, bytes.size() - 1);
    std::uniform_int_distribution<int> value(1, 255);
    for (int k = 0; k < 200; ++k) {
      std::vector<uint8_t> c = bytes;
      const size_t i = where(rng);
      c[i] ^= static_cast<uint8_t>(value(rng));
      SCOPED_TRACE(::testing::Message() << "byte " << i << " of " << bytes.size());
      expect_error_or_valid(c);
    }
  }
}

TEST(Draco, DecodeOfGarbage) {
  std::mt19937 rng(99);
  const std::vector<uint8_t> header = small_streams()[0];
  for (int k = 0; k < 300; ++k) {
    std::vector<uint8_t> c(1 + rng() % 400);
    for (uint8_t& b : c) b = static_cast<uint8_t>(rng());
    if (c[0] == 'D') c[0] = 'X';  // no Draco magic: must be rejected
    Result<TriMesh> r = draco_decode(c);
    EXPECT_FALSE(r.ok());
    // Behind a valid 11-byte header (magic, version, mesh, method): error or valid mesh.
    if (c.size() < 11) c.resize(11);
    std::copy(header.begin(), header.begin() + 11, c.begin());
    expect_error_or_valid(c);
  }
  Result<TriMesh> empty = draco_decode({});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::kParse);
}

}  // namespace
}  // namespace srwave
