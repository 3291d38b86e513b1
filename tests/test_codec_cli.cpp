// The codec commands end to end: srwave encode / decode / info on .srw files.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "sr_test_util.h"
#include "srwave/format.h"
#include "srwave/mesh_io.h"
#include "srwave/shapes.h"
#include "test_support.h"

namespace srwave {
namespace {

using testing::expect_bad_data;
using testing::run_cli;
using testing::sample_mesh;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// A noisy SR sphere (4 levels over an icosahedron), written in a shuffled vertex order.
const std::string& sr_sample() {
  static const std::string path = [] {
    testing::SrMesh sr = testing::subdivide(shapes::icosahedron(), 4, Predictor::kButterfly);
    for (Vec3d& p : sr.positions) p = normalized(p);
    testing::add_noise(sr.positions, 0.004, 11);
    TriMesh mesh = finest_mesh(sr.hierarchy, sr.positions);
    const std::string file = testing::temp_dir() + "/sphere_sr.ply";
    EXPECT_TRUE(write_mesh(file, mesh).ok());
    return file;
  }();
  return path;
}

TEST(CodecCli, EncodeDecodeInfoRoundTrip) {
  const std::string dir = testing::temp_dir();
  const std::string srw = dir + "/s.srw", out = dir + "/s.ply";
  auto enc = run_cli({"encode", sr_sample(), "-o", srw, "--bytes", "6000", "--json"});
  ASSERT_EQ(enc.exit_code, 0) << enc.err;
  const auto j = nlohmann::json::parse(enc.out);
  EXPECT_LE(j["bytes"].get<uint64_t>(), 6000u);
  EXPECT_EQ(j["bytes"].get<uint64_t>(), slurp(srw).size());
  EXPECT_EQ(j["levels"], 4);
  EXPECT_FALSE(j["input"]["remeshed"].get<bool>());
  EXPECT_GT(j["psnr_vs_sr_db"].get<double>(), 40);

  auto dec = run_cli({"decode", srw, "-o", out, "--json"});
  ASSERT_EQ(dec.exit_code, 0) << dec.err;
  auto mesh = read_mesh(out);
  ASSERT_TRUE(mesh.ok());
  EXPECT_EQ(mesh->vertex_count(), 2562u);
  EXPECT_EQ(mesh->face_count(), 5120u);

  auto info = run_cli({"info", srw, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto i = nlohmann::json::parse(info.out);
  EXPECT_EQ(i["levels"], 4);
  EXPECT_EQ(i["vertices"], 2562);
  EXPECT_EQ(i["bytes"].get<uint64_t>(), slurp(srw).size());
  ASSERT_FALSE(i["parts"].empty());
  EXPECT_TRUE(i["parts"][0].contains("estimated_distortion"));
  auto text = run_cli({"info", srw});
  ASSERT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("truncation points"), std::string::npos);
}

// --tangent-weight reaches the file (info reports it; 1 codes the tangential components like the
// normal ones, a larger whole stream); values outside [1/1024, 1] are usage errors.
TEST(CodecCli, TangentWeightOption) {
  const std::string dir = testing::temp_dir();
  for (const char* tau : {"1", "0.25"}) {
    const std::string srw = dir + "/t" + tau + ".srw";
    auto enc = run_cli({"encode", sr_sample(), "-o", srw, "--tangent-weight", tau, "--json"});
    ASSERT_EQ(enc.exit_code, 0) << enc.err;
    EXPECT_EQ(nlohmann::json::parse(enc.out)["tangent_weight"].get<double>(), std::stod(tau));
    auto info = run_cli({"info", srw, "--json"});
    ASSERT_EQ(info.exit_code, 0) << info.err;
    const auto i = nlohmann::json::parse(info.out);
    EXPECT_EQ(i["tangent_weight"].get<double>(), std::stod(tau));
    EXPECT_EQ(i["format_version"], format::kContainerVersion);
  }
  EXPECT_GT(slurp(dir + "/t1.srw").size(), slurp(dir + "/t0.25.srw").size());
  for (const char* bad : {"0", "2", "-0.5", "nan"})
    EXPECT_EQ(
        run_cli({"encode", sr_sample(), "-o", dir + "/bad.srw", "--tangent-weight", bad}).exit_code,
        2)
        << bad;
}

// --base-bits and --base-normal-bits reach the file (encode and info report them; the
// refinement decodes); values outside their ranges are usage errors.
TEST(CodecCli, BasePrecisionOptions) {
  const std::string dir = testing::temp_dir();
  for (const char* k : {"0", "3"}) {
    const std::string srw = dir + "/b" + k + ".srw", out = dir + "/b" + k + ".ply";
    auto enc = run_cli({"encode", sr_sample(), "-o", srw, "--bytes", "6000", "--base-bits", "10",
                        "--base-normal-bits", k, "--json"});
    ASSERT_EQ(enc.exit_code, 0) << enc.err;
    const auto e = nlohmann::json::parse(enc.out);
    EXPECT_EQ(e["base_position_bits"], 10);
    EXPECT_EQ(e["base_normal_bits"], std::stoi(k));
    auto info = run_cli({"info", srw, "--json"});
    ASSERT_EQ(info.exit_code, 0) << info.err;
    const auto i = nlohmann::json::parse(info.out);
    EXPECT_EQ(i["base_position_bits"], 10);
    EXPECT_EQ(i["base_normal_bits"], std::stoi(k));
    EXPECT_EQ(run_cli({"decode", srw, "-o", out}).exit_code, 0);
  }
  // The refinement's bytes are in the base mesh chunk.
  const auto base_bytes = [&](const char* k) {
    auto info = run_cli({"info", dir + "/b" + k + ".srw", "--json"});
    return nlohmann::json::parse(info.out)["chunks"]["base_mesh"].get<uint64_t>();
  };
  EXPECT_GT(base_bytes("3"), base_bytes("0"));
  for (const char* bad : {"-1", "9", "x"})
    EXPECT_EQ(run_cli({"encode", sr_sample(), "-o", dir + "/bad.srw", "--base-normal-bits", bad})
                  .exit_code,
              2)
        << bad;
}

// --transform reaches the file (encode and info report it); --no-update is --transform
// butterfly; auto writes the file of one of the two; a bad value or both options are usage
// errors.
TEST(CodecCli, TransformOption) {
  const std::string dir = testing::temp_dir();
  std::map<std::string, std::string> file;
  for (std::string t : {"lifted", "butterfly", "auto", "no-update"}) {
    const std::string srw = dir + "/tr-" + t + ".srw";
    std::vector<std::string> args = {"encode", sr_sample(), "-o", srw, "--bytes", "6000", "--json"};
    if (t == "no-update")
      args.push_back("--no-update");
    else
      args.insert(args.end(), {"--transform", t});
    auto enc = run_cli(args);
    ASSERT_EQ(enc.exit_code, 0) << enc.err;
    const std::string reported = nlohmann::json::parse(enc.out)["transform"];
    auto info = run_cli({"info", srw, "--json"});
    ASSERT_EQ(info.exit_code, 0) << info.err;
    EXPECT_EQ(nlohmann::json::parse(info.out)["transform"], reported) << t;
    const bool plain = t == "butterfly" || t == "no-update";
    if (t != "auto") {
      EXPECT_EQ(reported, plain ? "butterfly" : "lifted butterfly") << t;
    }
    file[t] = slurp(srw);
  }
  EXPECT_NE(file["lifted"], file["butterfly"]);
  EXPECT_EQ(file["no-update"], file["butterfly"]);
  EXPECT_TRUE(file["auto"] == file["lifted"] || file["auto"] == file["butterfly"]);
  // The text report names the transform coded, and says when auto chose it.
  auto text = run_cli({"encode", sr_sample(), "-o", dir + "/tr.srw", "--transform", "butterfly"});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("coding:  Butterfly, border rule pbsym"), std::string::npos) << text.out;
  text = run_cli({"encode", sr_sample(), "-o", dir + "/tr.srw", "--transform", "auto"});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("Butterfly (chosen by --transform auto)"), std::string::npos) << text.out;
  EXPECT_EQ(
      run_cli({"encode", sr_sample(), "-o", dir + "/bad.srw", "--transform", "haar"}).exit_code, 2);
  EXPECT_EQ(run_cli({"encode", sr_sample(), "-o", dir + "/bad.srw", "--transform", "lifted",
                     "--no-update"})
                .exit_code,
            2);
}

// --no-psnr skips the reconstruction only: the same file, no PSNR reported.
TEST(CodecCli, NoPsnrWritesTheSameFile) {
  const std::string dir = testing::temp_dir();
  const std::string with = dir + "/with.srw", without = dir + "/without.srw";
  ASSERT_EQ(run_cli({"encode", sr_sample(), "-o", with, "--bytes", "6000"}).exit_code, 0);
  auto enc = run_cli({"encode", sr_sample(), "-o", without, "--bytes", "6000", "--no-psnr"});
  ASSERT_EQ(enc.exit_code, 0) << enc.err;
  EXPECT_NE(enc.out.find("not measured"), std::string::npos);
  EXPECT_EQ(slurp(with), slurp(without));
  auto json =
      run_cli({"encode", sr_sample(), "-o", without, "--bytes", "6000", "--no-psnr", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_TRUE(nlohmann::json::parse(json.out)["psnr_vs_sr_db"].is_null());
}

TEST(CodecCli, PrefixesPatchBudgetsAndUndecodedPrediction) {
  const std::string dir = testing::temp_dir();
  const std::string srw = dir + "/s.srw";
  ASSERT_EQ(run_cli({"encode", sr_sample(), "-o", srw}).exit_code, 0);
  const uint64_t size = slurp(srw).size();
  auto half =
      run_cli({"decode", srw, "-o", dir + "/h.ply", "--bytes", std::to_string(size / 2), "--json"});
  ASSERT_EQ(half.exit_code, 0) << half.err;
  const auto j = nlohmann::json::parse(half.out);
  EXPECT_TRUE(j["truncated"].get<bool>());
  EXPECT_EQ(j["bytes_used"].get<uint64_t>(), size / 2);
  auto patches = run_cli(
      {"decode", srw, "-o", dir + "/p.ply", "--patches", "0:all,*:0", "--undecoded", "none"});
  EXPECT_EQ(patches.exit_code, 0) << patches.err;
  EXPECT_EQ(run_cli({"decode", srw, "-o", dir + "/p.ply", "--patches", "zero:all"}).exit_code, 2);
  EXPECT_EQ(run_cli({"decode", srw, "-o", dir + "/p.ply", "--undecoded", "loop"}).exit_code, 2);
  EXPECT_EQ(run_cli({"decode", srw, "-o", dir + "/p.ply", "--bytes", "10", "--bpv", "1"}).exit_code,
            2);
}

TEST(CodecCli, IrregularInputIsRemeshedFirst) {
  const std::string dir = testing::temp_dir();
  auto enc = run_cli({"encode", sample_mesh("elephant.off"), "-o", dir + "/e.srw", "--bpv", "16",
                      "--levels", "3", "--base-vertices", "100", "--json"});
  ASSERT_EQ(enc.exit_code, 0) << enc.err;
  const auto j = nlohmann::json::parse(enc.out);
  EXPECT_TRUE(j["input"]["remeshed"].get<bool>());
  EXPECT_EQ(j["levels"], 3);
  // 16 bits per input vertex.
  EXPECT_LE(j["bytes"].get<double>(), 16.0 * j["input"]["vertices"].get<double>() / 8);
  EXPECT_EQ(j["base_vertices"], 100);
}

// The base search under a byte budget: the codec's SR mesh, then a quarter and a half of its
// base at one level more and twice it at its levels. Fandisk at 8 bits per input vertex keeps the
// quarter (116 base vertices at 6 levels, as the rate of docs/rd.md does with --transform auto;
// twice the base, 202 at 5 levels, comes farther): the file is the one nearest the input, the same
// with any --threads, and what a decoder gives of it measures as the search said; off, the first SR
// mesh's file.
TEST(CodecCli, BaseSearchKeepsTheSrMeshNearestTheInput) {
  const std::string dir = testing::temp_dir(), input = sample_mesh("fandisk.off");
  const std::string srw = dir + "/search.srw";
  auto enc = run_cli({"encode", input, "-o", srw, "--bpv", "8", "--clusters", "1", "--threads", "2",
                      "--sr-output", dir + "/search_sr.ply", "--json"});
  ASSERT_EQ(enc.exit_code, 0) << enc.err;
  const auto j = nlohmann::json::parse(enc.out);
  const auto& trials = j["base_search"];
  // Fandisk's quarter base stops at the error bound above half the base: no half.
  ASSERT_EQ(trials.size(), 3u) << enc.out;
  const int levels = trials[0]["levels"];
  const uint32_t base = trials[0]["base_vertices"];
  size_t best = 0, chosen_count = 0;
  for (size_t i = 0; i < trials.size(); ++i) {
    if (i > 0) {
      // The smaller target at one level more, the larger at the codec's levels. The error bound
      // may keep more base vertices than the target, never fewer.
      const bool larger = i + 1 == trials.size();
      EXPECT_EQ(trials[i]["levels"], levels + (larger ? 0 : 1));
      if (larger)  // no bound: the target is met
        EXPECT_EQ(trials[i]["base_vertices"].get<uint32_t>(), 2 * base);
      else
        EXPECT_GE(trials[i]["base_vertices"].get<uint32_t>(), base / 4);
    }
    ASSERT_FALSE(trials[i]["bytes"].is_null()) << enc.out;
    EXPECT_LE(trials[i]["bytes"].get<double>(), j["input"]["vertices"].get<double>());  // 8 bpv
    if (trials[i]["psnr_input_db"].get<double>() > trials[best]["psnr_input_db"].get<double>())
      best = i;
    chosen_count += trials[i]["chosen"].get<bool>();
  }
  EXPECT_EQ(chosen_count, 1u);
  EXPECT_TRUE(trials[best]["chosen"].get<bool>());
  EXPECT_EQ(best, 1u) << enc.out;  // the quarter comes nearer the input
  EXPECT_EQ(j["levels"], trials[best]["levels"]);
  EXPECT_EQ(j["base_vertices"], trials[best]["base_vertices"]);
  EXPECT_EQ(j["bytes"], trials[best]["bytes"]);
  // The decoded file, measured as the search measures (200 000 samples a direction).
  ASSERT_EQ(run_cli({"decode", srw, "-o", dir + "/search.ply"}).exit_code, 0);
  auto d = run_cli({"distance", input, dir + "/search.ply", "--samples", "200000", "--json"});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_NEAR(nlohmann::json::parse(d.out)["psnr_db"].get<double>(),
              trials[best]["psnr_input_db"].get<double>(), 0.01);
  // --sr-output writes the SR mesh that was coded.
  auto sr = read_mesh(dir + "/search_sr.ply");
  ASSERT_TRUE(sr.ok());
  EXPECT_EQ(sr->vertex_count(), trials[best]["sr_vertices"].get<size_t>());
  EXPECT_NE(sr->vertex_count(), trials[0]["sr_vertices"].get<size_t>());
  // The same bytes on one thread.
  ASSERT_EQ(run_cli({"encode", input, "-o", dir + "/one.srw", "--bpv", "8", "--clusters", "1",
                     "--threads", "1"})
                .exit_code,
            0);
  EXPECT_EQ(slurp(dir + "/one.srw"), slurp(srw));
  // Off: the first SR mesh only, the file the search measured as its first trial.
  auto off = run_cli({"encode", input, "-o", dir + "/off.srw", "--bpv", "8", "--clusters", "1",
                      "--base-search", "off", "--json"});
  ASSERT_EQ(off.exit_code, 0) << off.err;
  const auto k = nlohmann::json::parse(off.out);
  ASSERT_EQ(k["base_search"].size(), 1u);
  EXPECT_EQ(k["base_vertices"], base);
  EXPECT_EQ(k["bytes"], trials[0]["bytes"]);
  EXPECT_EQ(run_cli({"encode", input, "-o", dir + "/x.srw", "--base-search", "maybe"}).exit_code,
            2);
}

// The base search at the budget's edges (elephant: its quarter base stops at the error bound
// above half the base, so there is one smaller alternative, and one larger). A budget below the
// codec's fixed part that the smaller base fits: coded with it, and refused with the search off;
// below every fixed part, the message names the smallest. A PSNR target, or an explicit base size:
// one SR mesh. No budget (the whole stream): the search too, the nearest file kept. An explicit
// --base-max-error 0 leaves the smaller bases unbounded: their targets are met exactly, so the
// half is remeshed too, and the larger base takes the same bound.
TEST(CodecCli, BaseSearchAtTheBudgetsEdges) {
  const std::string dir = testing::temp_dir(), input = sample_mesh("elephant.off");
  const auto encode = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"encode", input, "-o", dir + "/edge.srw", "--clusters", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_cli(args);
  };
  const std::string fixed = "bytes of the header, base mesh and segmentation";
  const auto fits = encode({"--bytes", "1300", "--json"});
  ASSERT_EQ(fits.exit_code, 0) << fits.err;
  const auto f = nlohmann::json::parse(fits.out);
  ASSERT_EQ(f["base_search"].size(), 3u) << fits.out;
  for (size_t over : {0, 2}) {  // the codec's base and twice it
    EXPECT_TRUE(f["base_search"][over]["bytes"].is_null());
    EXPECT_NE(f["base_search"][over]["refused"].get<std::string>().find(fixed), std::string::npos);
  }
  EXPECT_TRUE(f["base_search"][1]["chosen"].get<bool>());
  EXPECT_EQ(f["base_vertices"], f["base_search"][1]["base_vertices"]);
  EXPECT_LE(f["bytes"].get<int>(), 1300);
  const auto refused = encode({"--bytes", "1300", "--base-search", "off"});
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  const auto smallest = [&](const std::string& err) {
    const size_t end = err.find(" " + fixed);
    if (end == std::string::npos) return -1;
    const size_t begin = err.rfind(' ', end - 1);
    return std::stoi(err.substr(begin + 1, end - begin - 1));
  };
  const auto none = encode({"--bytes", "600"});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_GT(smallest(none.err), 600) << none.err;
  EXPECT_LT(smallest(none.err), smallest(refused.err)) << none.err << refused.err;
  // No search under a PSNR target (against each SR mesh, so no common measure) or with a base
  // size given.
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{"--psnr", "60", "--json"},
        std::vector<std::string>{"--bpv", "8", "--base-vertices", "200", "--json"}}) {
    auto plain = encode(extra);
    ASSERT_EQ(plain.exit_code, 0) << plain.err;
    EXPECT_EQ(nlohmann::json::parse(plain.out)["base_search"].size(), 1u);
  }
  // Without a budget (the whole stream) the search applies too: the nearest file is kept.
  const auto whole = encode({"--json"});
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  const auto wj = nlohmann::json::parse(whole.out);
  const auto& w = wj["base_search"];
  ASSERT_EQ(w.size(), 3u) << whole.out;
  size_t nearest = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    ASSERT_FALSE(w[i]["bytes"].is_null()) << whole.out;
    if (w[i]["psnr_input_db"].get<double>() > w[nearest]["psnr_input_db"].get<double>())
      nearest = i;
  }
  EXPECT_TRUE(w[nearest]["chosen"].get<bool>()) << whole.out;
  EXPECT_EQ(nearest, 2u) << whole.out;  // twice the base: the highest floor
  EXPECT_EQ(wj["base_vertices"], w[nearest]["base_vertices"]);
  EXPECT_EQ(wj["bytes"], w[nearest]["bytes"]);
  EXPECT_FALSE(wj["psnr_vs_sr_db"].is_null()) << whole.out;
  const auto unbounded = encode({"--bytes", "1300", "--base-max-error", "0", "--json"});
  ASSERT_EQ(unbounded.exit_code, 0) << unbounded.err;
  const auto u = nlohmann::json::parse(unbounded.out)["base_search"];
  ASSERT_EQ(u.size(), 4u) << unbounded.out;
  const uint32_t base = u[0]["base_vertices"];
  const int levels = u[0]["levels"];
  const uint32_t targets[] = {base / 4, base / 2, 2 * base};
  for (size_t i = 1; i < 4; ++i) {
    EXPECT_EQ(u[i]["base_vertices"].get<uint32_t>(), targets[i - 1]) << i;
    EXPECT_EQ(u[i]["levels"].get<int>(), levels + (i < 3)) << i;
  }
}

// A mesh of polygons (CGAL's double torus of quads): refused with a hint, encoded and decoded
// with --triangulate.
TEST(CodecCli, PolygonInputWithTriangulate) {
  const std::string dir = testing::temp_dir(), mesh = sample_mesh("double-torus-example.off");
  const auto refused = run_cli({"encode", mesh, "-o", dir + "/t.srw"});
  testing::expect_bad_data(refused, mesh, "polygon faces");
  EXPECT_NE(refused.err.find("--triangulate"), std::string::npos) << refused.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/t.srw"));
  auto enc = run_cli({"encode", mesh, "--triangulate", "-o", dir + "/t.srw", "--json"});
  ASSERT_EQ(enc.exit_code, 0) << enc.err;
  const auto j = nlohmann::json::parse(enc.out);
  EXPECT_TRUE(j["input"]["remeshed"].get<bool>());
  EXPECT_EQ(j["input"]["vertices"], 231);
  const auto dec = run_cli({"decode", dir + "/t.srw", "-o", dir + "/t.ply"});
  EXPECT_EQ(dec.exit_code, 0) << dec.err;
  const auto info = run_cli({"info", mesh, "--triangulate", "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["faces"], 466);
}

// --creases: the remeshing keeps fandisk's creases on base edges and the encoder cuts the patches
// along them (several patches with one roughness cluster); the plain run is one patch.
TEST(CodecCli, CreasesOption) {
  const std::string dir = testing::temp_dir();
  // clang-format off
  std::vector<std::string> args = {"encode", sample_mesh("fandisk.off"), "-o", dir + "/fd.srw",
                                   "--bpv", "4", "--levels", "3", "--base-vertices", "100",
                                   "--clusters", "1", "--border", "pb", "--json"};
  // clang-format on
  auto automatic = run_cli(args);  // the default, auto: fandisk is a CAD part
  ASSERT_EQ(automatic.exit_code, 0) << automatic.err;
  const auto a = nlohmann::json::parse(automatic.out);
  EXPECT_EQ(a["crease_angle_degrees"], 45.0);
  EXPECT_GE(a["patches"].get<int>(), 8);  // fandisk's sides between its creases
  args.insert(args.end(), {"--creases", "off"});
  auto plain = run_cli(args);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(nlohmann::json::parse(plain.out)["patches"], 1);
  EXPECT_EQ(nlohmann::json::parse(plain.out)["crease_angle_degrees"], 0.0);
  args.back() = "30";
  auto creased = run_cli(args);
  ASSERT_EQ(creased.exit_code, 0) << creased.err;
  const auto j = nlohmann::json::parse(creased.out);
  EXPECT_GE(j["patches"].get<int>(), 8);
  EXPECT_EQ(j["segmentation_level"], 0);
  EXPECT_EQ(j["crease_angle_degrees"], 30.0);
  auto info = run_cli({"info", dir + "/fd.srw", "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  auto remeshed = run_cli({"remesh", sample_mesh("fandisk.off"), "-o", dir + "/fd.ply",
                           "--base-vertices", "100", "--levels", "3", "--creases", "30", "--json"});
  ASSERT_EQ(remeshed.exit_code, 0) << remeshed.err;
  EXPECT_EQ(nlohmann::json::parse(remeshed.out)["flipped_faces"], 0);
  EXPECT_EQ(nlohmann::json::parse(remeshed.out)["crease_angle_degrees"], 30.0);
  // An organic mesh: auto keeps no creases, and codes what --creases off codes.
  std::string files[2];
  for (int k = 0; k < 2; ++k) {
    const std::string out = dir + "/el" + std::to_string(k) + ".srw";
    std::vector<std::string> el = {
        "encode", sample_mesh("elephant.off"), "-o", out, "--bpv", "12", "--levels",
        "3",      "--base-vertices",           "300"};
    if (k) el.insert(el.end(), {"--creases", "off"});
    auto r = run_cli(el);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    files[k] = slurp(out);
  }
  EXPECT_FALSE(files[0].empty());
  EXPECT_EQ(files[0], files[1]);
  for (const char* bad : {"200", "180", "sharp", "-5"})
    EXPECT_EQ(
        run_cli({"encode", sample_mesh("fandisk.off"), "-o", dir + "/bad.srw", "--creases", bad})
            .exit_code,
        2)
        << bad;
}

TEST(CodecCli, BadInputAndUsage) {
  const std::string dir = testing::temp_dir();
  const std::string srw = dir + "/s.srw";
  ASSERT_EQ(run_cli({"encode", sr_sample(), "-o", srw, "--bytes", "5000"}).exit_code, 0);
  const std::string good = slurp(srw);
  EXPECT_EQ(run_cli({"encode", sr_sample(), "-o", srw, "--bytes", "100", "--bpv", "2"}).exit_code,
            2);
  auto tiny = run_cli({"encode", sr_sample(), "-o", dir + "/t.srw", "--bytes", "50"});
  EXPECT_EQ(tiny.exit_code, 2);
  EXPECT_NE(tiny.err.find("below"), std::string::npos) << tiny.err;
  expect_bad_data(run_cli({"encode", dir + "/missing.ply", "-o", srw}), "missing.ply", "");
  // Non-manifold input: neither SR nor remeshable.
  const std::string nm = dir + "/nonmanifold.off";
  write_bytes(nm, "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n");
  expect_bad_data(run_cli({"encode", nm, "-o", dir + "/nm.srw"}), "nonmanifold.off", "manifold");

  // Damaged .srw files: truncated header, wrong magic, a flipped byte, garbage. A failed decode
  // leaves an existing output file alone.
  const std::string out = dir + "/keep.ply";
  write_bytes(out, "precious");
  const std::string bad = dir + "/bad.srw";
  write_bytes(bad, good.substr(0, 12));
  expect_bad_data(run_cli({"decode", bad, "-o", out}), "bad.srw", "truncated");
  write_bytes(bad, "XXXX" + good.substr(4));
  expect_bad_data(run_cli({"decode", bad, "-o", out}), "bad.srw", "magic");
  std::string flipped = good;
  flipped[good.size() - 3] ^= 0x40;
  write_bytes(bad, flipped);
  expect_bad_data(run_cli({"decode", bad, "-o", out}), "bad.srw", "checksum");
  std::mt19937 rng(5);
  std::string garbage(3000, '\0');
  for (char& c : garbage) c = static_cast<char>(rng());
  write_bytes(bad, garbage);
  expect_bad_data(run_cli({"decode", bad, "-o", out}), "bad.srw", "");
  expect_bad_data(run_cli({"info", bad}), "bad.srw", "");
  EXPECT_EQ(slurp(out), "precious");
}

}  // namespace
}  // namespace srwave
