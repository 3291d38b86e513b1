// End-to-end tests of the srwave command line: exit statuses, messages, JSON, round trips.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "srwave/mesh_io.h"
#include "test_support.h"

namespace srwave {
namespace {

using testing::expect_bad_data;
using testing::run_cli;
using testing::sample_mesh;

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Cli, BadUsageExitsWithTwo) {
  EXPECT_EQ(run_cli({}).exit_code, 2);
  EXPECT_EQ(run_cli({"frobnicate"}).exit_code, 2);
  EXPECT_EQ(run_cli({"subdivide", sample_mesh("elephant.off"), "-o", "/tmp/x.ply"}).exit_code, 2);
  EXPECT_EQ(run_cli({"subdivide", sample_mesh("elephant.off"), "-o", "/tmp/x.ply", "--levels", "2",
                     "--scheme", "loop"})
                .exit_code,
            2);
  const auto r =
      run_cli({"analyze", sample_mesh("elephant.off"), "-o", "/tmp/x.srwc", "--levels", "two"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--levels"), std::string::npos);
  EXPECT_EQ(run_cli({"--help"}).exit_code, 0);
}

TEST(Cli, InfoOnAnIrregularSample) {
  const auto r = run_cli({"info", sample_mesh("elephant.off"), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["vertices"], 2775);
  EXPECT_EQ(j["faces"], 5558);
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["boundary_loops"], 0);
  EXPECT_EQ(j["genus"], 3);
  EXPECT_EQ(j["manifold"], true);
  EXPECT_EQ(j["subdivision_connectivity"]["detected"], false);
  EXPECT_GT(j["bounding_box"]["diagonal"].get<double>(), 1.0);
  const auto text = run_cli({"info", sample_mesh("elephant.off")});
  EXPECT_NE(text.out.find("genus 3"), std::string::npos);
  // Its sharp edges lie scattered (many ends): the automatic --creases takes none. Fandisk's form
  // chains between corners: 45 degrees.
  const auto& c = j["creases"];
  EXPECT_EQ(c["angle_degrees"], 45.0);
  EXPECT_GT(c["ends"].get<double>(), 0.1 * c["edges"].get<double>());
  EXPECT_EQ(c["automatic_angle_degrees"], 0.0);
  EXPECT_NE(text.out.find("--creases auto takes none"), std::string::npos) << text.out;
  const auto fandisk = run_cli({"info", sample_mesh("fandisk.off"), "--json"});
  ASSERT_EQ(fandisk.exit_code, 0) << fandisk.err;
  const auto f = nlohmann::json::parse(fandisk.out)["creases"];
  EXPECT_LE(f["ends"].get<double>(), 0.1 * f["edges"].get<double>());
  EXPECT_GT(f["corners"].get<int>(), 0);
  EXPECT_EQ(f["automatic_angle_degrees"], 45.0);
}

TEST(Cli, SubdivideAnalyzeSynthesizeRoundTrip) {
  const std::string dir = testing::temp_dir();
  const std::string sr = dir + "/fandisk-sr.ply", coeffs = dir + "/c.srwc",
                    back = dir + "/back.ply";
  auto s = run_cli({"subdivide", sample_mesh("fandisk.off"), "-o", sr, "--levels", "2"});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto info = nlohmann::json::parse(run_cli({"info", sr, "--json"}).out);
  EXPECT_EQ(info["subdivision_connectivity"]["levels"], 2);
  EXPECT_EQ(info["subdivision_connectivity"]["base_vertices"], 6475);
  EXPECT_EQ(info["subdivision_connectivity"]["coarse_to_fine_order"], true);
  EXPECT_EQ(info["genus"], 0);

  // Butterfly-subdivided: Butterfly coefficients vanish, lazy ones do not.
  auto a = run_cli({"analyze", sr, "-o", coeffs, "--predict", "butterfly", "--json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  auto stats = nlohmann::json::parse(a.out);
  const double diag = stats["bbox_diagonal"];
  ASSERT_EQ(stats["level_stats"].size(), 2u);
  for (const auto& level : stats["level_stats"])
    EXPECT_LE(level["max_norm"].get<double>(), 1e-12 * diag);
  a = run_cli({"analyze", sr, "-o", coeffs, "--predict", "lazy", "--json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  stats = nlohmann::json::parse(a.out);
  EXPECT_GT(stats["level_stats"][0]["max_norm"].get<double>(), 1e-4 * diag);

  auto y = run_cli({"synthesize", coeffs, "-o", back});
  ASSERT_EQ(y.exit_code, 0) << y.err;
  auto original = read_mesh(sr), rebuilt = read_mesh(back);
  ASSERT_TRUE(original.ok() && rebuilt.ok());
  ASSERT_EQ(original->positions.size(), rebuilt->positions.size());
  EXPECT_EQ(original->triangles, rebuilt->triangles);
  double e = 0;
  for (size_t v = 0; v < original->positions.size(); ++v)
    e = std::max(e, norm(original->positions[v] - rebuilt->positions[v]));
  EXPECT_LE(e, 1e-9 * diag);
}

TEST(Cli, AnalyzeDetectsShuffledMeshesAndPartialLevels) {
  const std::string dir = testing::temp_dir();
  const std::string sr = dir + "/sr.ply", shuffled = dir + "/shuffled.obj";
  ASSERT_EQ(run_cli({"subdivide", sample_mesh("elephant.off"), "-o", sr, "--levels", "3",
                     "--scheme", "midpoint"})
                .exit_code,
            0);
  auto mesh = read_mesh(sr);
  ASSERT_TRUE(mesh.ok());
  std::mt19937 rng(4);
  std::vector<uint32_t> perm(mesh->positions.size());
  std::iota(perm.begin(), perm.end(), 0u);
  std::shuffle(perm.begin(), perm.end(), rng);
  TriMesh s;
  s.positions.resize(perm.size());
  for (size_t v = 0; v < perm.size(); ++v) s.positions[perm[v]] = mesh->positions[v];
  for (Tri t : mesh->triangles) s.triangles.push_back({perm[t[1]], perm[t[2]], perm[t[0]]});
  std::shuffle(s.triangles.begin(), s.triangles.end(), rng);
  ASSERT_TRUE(write_mesh(shuffled, s).ok());

  auto a = run_cli({"analyze", shuffled, "-o", dir + "/c.srwc", "--json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  auto j = nlohmann::json::parse(a.out);
  EXPECT_EQ(j["levels"], 3);
  EXPECT_EQ(j["base_vertices"], 2775);
  const auto info = nlohmann::json::parse(run_cli({"info", shuffled, "--json"}).out);
  EXPECT_EQ(info["subdivision_connectivity"]["coarse_to_fine_order"], false);

  a = run_cli({"analyze", shuffled, "-o", dir + "/c2.srwc", "--levels", "2", "--json"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  j = nlohmann::json::parse(a.out);
  EXPECT_EQ(j["levels"], 2);
  EXPECT_EQ(j["base_vertices"], 2775 + 8337);  // level 1 of the elephant: V + E

  expect_bad_data(run_cli({"analyze", shuffled, "-o", dir + "/c3.srwc", "--levels", "4"}), shuffled,
                  "only 3 subdivision levels");
  // The synthesised mesh lists the same points (coarse to fine).
  ASSERT_EQ(run_cli({"synthesize", dir + "/c.srwc", "-o", dir + "/back.ply"}).exit_code, 0);
  auto back = read_mesh(dir + "/back.ply");
  ASSERT_TRUE(back.ok());
  auto less = [](const Vec3d& p, const Vec3d& q) {
    return std::tie(p.x, p.y, p.z) < std::tie(q.x, q.y, q.z);
  };
  std::vector<Vec3d> p1 = s.positions, p2 = back->positions;
  std::sort(p1.begin(), p1.end(), less);
  std::sort(p2.begin(), p2.end(), less);
  ASSERT_EQ(p1.size(), p2.size());
  double e = 0;
  for (size_t i = 0; i < p1.size(); ++i) e = std::max(e, norm(p1[i] - p2[i]));
  EXPECT_LE(e, 1e-12);
}

TEST(Cli, RejectsMeshesThatAreNotSemiRegular) {
  for (const char* name : {"bunny00.off", "fandisk.off", "armadillo.off"}) {
    const std::string path = sample_mesh(name);
    expect_bad_data(run_cli({"analyze", path, "-o", testing::temp_dir() + "/c.srwc"}), path,
                    "no subdivision connectivity");
  }
}

TEST(Cli, BadInputsGiveOneLineErrors) {
  const std::string dir = testing::temp_dir();
  struct BadFile {
    std::string name, content, words;
  };
  std::string binary_ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float "
      "y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  binary_ply += std::string(20, '\0');  // 36 bytes of vertices needed
  const std::vector<BadFile> files = {
      {"empty.off", "", ""},
      {"truncated.ply", binary_ply, "truncated"},
      {"nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "non-finite"},
      {"range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "vertex 7"},
      {"polygon.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n", "polygon"},
      {"garbage.stl", std::string("\x01\x02\x03garbage", 10), ""},
  };
  for (const BadFile& f : files) {
    const std::string path = dir + "/" + f.name;
    write_text(path, f.content);
    for (const char* command : {"info", "subdivide", "analyze"}) {
      std::vector<std::string> args = {command, path};
      if (std::string(command) != "info") args.insert(args.end(), {"-o", dir + "/out.ply"});
      if (std::string(command) == "subdivide") args.insert(args.end(), {"--levels", "1"});
      expect_bad_data(run_cli(args), path, f.words);
    }
  }
  // Non-manifold: three faces on one edge. Readable (info reports it), not subdividable.
  const std::string nm = dir + "/nonmanifold.off";
  write_text(nm, "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n");
  const auto info = run_cli({"info", nm, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["manifold"], false);
  EXPECT_EQ(j["non_manifold_edges"], 1);
  expect_bad_data(run_cli({"subdivide", nm, "-o", dir + "/o.ply", "--levels", "1"}), nm,
                  "non-manifold edge");
  expect_bad_data(run_cli({"analyze", nm, "-o", dir + "/o.srwc"}), nm, "non-manifold");
  expect_bad_data(run_cli({"info", dir + "/missing.off"}), dir + "/missing.off", "cannot open");
}

TEST(Cli, CorruptCoefficientFilesAndAtomicOutputs) {
  const std::string dir = testing::temp_dir();
  const std::string sr = dir + "/sr.ply", coeffs = dir + "/c.srwc", out = dir + "/keep.ply";
  ASSERT_EQ(
      run_cli({"subdivide", sample_mesh("elephant.off"), "-o", sr, "--levels", "1"}).exit_code, 0);
  ASSERT_EQ(run_cli({"analyze", sr, "-o", coeffs}).exit_code, 0);
  std::string bytes = slurp(coeffs);
  write_text(out, "precious");
  bytes[bytes.size() / 2] ^= 0x10;
  write_text(dir + "/flipped.srwc", bytes);
  expect_bad_data(run_cli({"synthesize", dir + "/flipped.srwc", "-o", out}), "flipped.srwc",
                  "checksum");
  write_text(dir + "/short.srwc", bytes.substr(0, bytes.size() / 3));
  expect_bad_data(run_cli({"synthesize", dir + "/short.srwc", "-o", out}), "short.srwc",
                  "truncated");
  write_text(dir + "/mesh.srwc", slurp(sr));
  expect_bad_data(run_cli({"synthesize", dir + "/mesh.srwc", "-o", out}), "mesh.srwc", "magic");
  EXPECT_EQ(slurp(out), "precious");  // failed commands leave existing outputs alone
  // An unwritable destination is reported, not crashed on.
  expect_bad_data(run_cli({"synthesize", coeffs, "-o", dir + "/no/such/dir/x.ply"}), "x.ply", "");
  // No temporary files are left behind.
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace srwave

namespace srwave {
namespace {

TEST(Cli, PatchBasedAnalysisRoundTripsWithEveryBorderRule) {
  const std::string dir = testing::temp_dir();
  const std::string sr = dir + "/sr.ply";
  ASSERT_EQ(run_cli({"subdivide", sample_mesh("elephant.off"), "-o", sr, "--levels", "2",
                     "--scheme", "midpoint"})
                .exit_code,
            0);
  auto original = read_mesh(sr);
  ASSERT_TRUE(original.ok());
  const double diag = bounding_box(original->positions).diagonal();
  for (const char* rule : {"nopb", "pb", "pbsym"}) {
    const std::string coeffs = dir + "/" + rule + ".srwc", back = dir + "/" + rule + ".ply";
    auto a = run_cli({"analyze", sr, "-o", coeffs, "--border", rule, "--json"});
    ASSERT_EQ(a.exit_code, 0) << a.err;
    const auto j = nlohmann::json::parse(a.out);
    EXPECT_EQ(j["patches"]["border_rule"], rule);
    EXPECT_GT(j["patches"]["count"].get<int>(), 1);
    EXPECT_GT(j["patches"]["border_vertices"].get<int>(), 0);
    ASSERT_EQ(run_cli({"synthesize", coeffs, "-o", back}).exit_code, 0);
    auto rebuilt = read_mesh(back);
    ASSERT_TRUE(rebuilt.ok());
    double e = 0;
    for (size_t v = 0; v < original->positions.size(); ++v)
      e = std::max(e, norm(original->positions[v] - rebuilt->positions[v]));
    EXPECT_LE(e, 1e-9 * diag) << rule;
  }
  // The rules give different coefficients (so the file really carries the rule).
  EXPECT_NE(slurp(dir + "/pb.srwc"), slurp(dir + "/nopb.srwc"));
  EXPECT_EQ(run_cli({"analyze", sr, "-o", dir + "/x.srwc", "--border", "pb", "--predict", "lazy"})
                .exit_code,
            2);
  EXPECT_EQ(run_cli({"analyze", sr, "-o", dir + "/x.srwc", "--border", "sym"}).exit_code, 2);
}

}  // namespace
}  // namespace srwave
