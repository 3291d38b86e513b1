// `srwave rd` end to end: the CSV's rows and columns, PSNR against bits, the Draco rows and the
// comparison, the plot, usage and data errors.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sr_test_util.h"
#include "srwave/mesh_io.h"
#include "srwave/shapes.h"

namespace srwave {
namespace {

using testing::run_cli;
using testing::temp_dir;

// A bumpy sphere with subdivision connectivity (4 levels over an icosahedron), as a PLY file.
std::string sr_sphere_file() {
  static const std::string path = [] {
    testing::SrMesh sr = testing::subdivide(shapes::icosahedron(), 4, Predictor::kLazy);
    for (Vec3d& p : sr.positions) {
      p = normalized(p);
      p = p * (1 + 0.05 * std::sin(7 * p.x) * std::sin(5 * p.y) + 0.02 * std::cos(11 * p.z));
    }
    const std::string file = temp_dir() + "/sphere.ply";
    EXPECT_TRUE(write_mesh(file, finest_mesh(sr.hierarchy, sr.positions)).ok());
    return file;
  }();
  return path;
}

using Row = std::map<std::string, std::string>;

std::vector<Row> read_csv(const std::string& path, std::vector<std::string>* header = nullptr) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> columns;
  std::vector<Row> rows;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    if (!s.empty() && s.back() == ',') out.push_back("");
    return out;
  };
  if (!std::getline(in, line)) return rows;
  columns = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    EXPECT_EQ(cells.size(), columns.size()) << line;
    Row row;
    for (size_t k = 0; k < columns.size() && k < cells.size(); ++k) row[columns[k]] = cells[k];
    rows.push_back(row);
  }
  if (header) *header = columns;
  return rows;
}

bool one_line_error(const std::string& err) {
  return err.rfind("srwave: ", 0) == 0 && err.find('\n') == err.size() - 1;
}

TEST(RdCli, SrMeshCurveDracoRowsComparisonAndPlot) {
  const std::string dir = temp_dir(), csv = dir + "/rd.csv", png = dir + "/rd.png";
  const auto r =
      run_cli({"rd", sr_sphere_file(), "--bpv", "8,2,16,4", "--draco", "--draco-bits", "8,10,12",
               "--samples", "20000", "--threads", "2", "-o", csv, "--plot", png, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> header;
  const auto rows = read_csv(csv, &header);
  EXPECT_EQ(header,
            (std::vector<std::string>{"codec", "param", "bytes", "bpv", "psnr_input_db",
                                      "psnr_sr_db", "hausdorff_rel", "encode_s", "decode_s"}));
  std::vector<Row> srwave, draco;
  for (const Row& row : rows) {
    if (row.at("codec") == "srwave") srwave.push_back(row);
    if (row.at("codec") == "draco") draco.push_back(row);
  }
  ASSERT_EQ(srwave.size(), 4u);
  ASSERT_EQ(draco.size(), 3u);
  EXPECT_EQ(rows.front().at("codec"), "sr_mesh");  // the floor: an SR input is its own SR mesh
  EXPECT_EQ(rows.front().at("psnr_input_db"), "inf");
  // Rates in ascending order; each file within its budget; PSNR grows with the rate.
  const uint32_t vertices = 2562;
  const double asked[] = {2, 4, 8, 16};
  for (size_t i = 0; i < srwave.size(); ++i) {
    EXPECT_DOUBLE_EQ(std::stod(srwave[i].at("param")), asked[i]);
    const double bytes = std::stod(srwave[i].at("bytes"));
    EXPECT_LE(bytes, std::floor(asked[i] * vertices / 8));
    EXPECT_NEAR(std::stod(srwave[i].at("bpv")), 8 * bytes / vertices, 1e-4);
    EXPECT_FALSE(srwave[i].at("psnr_sr_db").empty());
    if (i == 0) continue;
    EXPECT_GT(std::stod(srwave[i].at("psnr_input_db")),
              std::stod(srwave[i - 1].at("psnr_input_db")));
    EXPECT_GT(std::stod(srwave[i].at("psnr_sr_db")), std::stod(srwave[i - 1].at("psnr_sr_db")));
  }
  for (size_t i = 0; i < draco.size(); ++i) {
    EXPECT_TRUE(draco[i].at("psnr_sr_db").empty());
    if (i > 0) {
      EXPECT_GT(std::stod(draco[i].at("bytes")), std::stod(draco[i - 1].at("bytes")));
      EXPECT_GT(std::stod(draco[i].at("psnr_input_db")),
                std::stod(draco[i - 1].at("psnr_input_db")));
    }
  }
  // The comparison at Draco's 8- and 10-bit points, with the targets.
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["comparison"].size(), 3u);
  const auto& c8 = j["comparison"][0];
  EXPECT_EQ(c8["draco_bits"].get<int>(), 8);
  EXPECT_NEAR(c8["target_ratio"].get<double>(), 1.0 / 3, 1e-12);
  EXPECT_NEAR(j["comparison"][1]["target_ratio"].get<double>(), 2.0 / 3, 1e-12);
  EXPECT_TRUE(j["comparison"][2]["target_ratio"].is_null());
  if (c8["reached"].get<bool>()) {
    EXPECT_NEAR(c8["ratio"].get<double>(),
                c8["srwave_bytes"].get<double>() / c8["draco_bytes"].get<double>(), 1e-9);
  }
  EXPECT_TRUE(j["floor"]["psnr_db"].is_null());  // infinite
  EXPECT_EQ(j["sr"]["vertices"].get<uint32_t>(), vertices);
  for (const auto& row : j["rows"])
    if (row["codec"] == "srwave") {
      EXPECT_LT(row["decode_deviation_rel"].get<double>(), 1e-9);
    }
  // The plot is a PNG.
  std::ifstream image(png, std::ios::binary);
  char magic[4] = {};
  image.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

TEST(RdCli, IrregularInputIsRemeshedOnceAndHasAFloor) {
  const std::string csv = temp_dir() + "/fandisk.csv";
  const auto r = run_cli({"rd", testing::sample_mesh("fandisk.off"), "--levels", "3",
                          "--base-vertices", "100", "--base-bits", "12", "--bpv", "2,8",
                          "--samples", "20000", "--threads", "2", "-o", csv});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = read_csv(csv);
  ASSERT_EQ(rows.size(), 3u);
  const double floor = std::stod(rows[0].at("psnr_input_db"));
  EXPECT_GT(floor, 50);
  EXPECT_LT(floor, 120);
  // No Draco without --draco; every srwave point stays below the remeshing floor.
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("codec"), "srwave");
    EXPECT_LT(std::stod(rows[i].at("psnr_input_db")), floor + 0.5);
  }
  EXPECT_GT(std::stod(rows[2].at("psnr_input_db")), std::stod(rows[1].at("psnr_input_db")));
  EXPECT_NE(r.out.find("remeshing floor"), std::string::npos);
}

// With the automatic base size each rate codes the SR mesh of the base search nearest the input
// (sr_input.h); the floor is the nearest SR mesh's. Off: the first SR mesh at every rate. At 4
// bits per input vertex only elephant's smaller base fits (docs/rd.md), so the search codes that
// rate with it and off skips it; at 16 the larger base comes nearest.
TEST(RdCli, BaseSearchChoosesTheSrMeshPerRate) {
  const std::string csv = temp_dir() + "/search.csv";
  for (const std::string search : {"on", "off"}) {
    const auto r = run_cli({"rd", testing::sample_mesh("elephant.off"), "--bpv", "4,16", "--full",
                            "--clusters", "1", "--samples", "20000", "--base-search", search, "-o",
                            csv, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    const auto& meshes = j["base_search"];
    // On: a quarter and a half of the base, then twice it; elephant's quarter stops at the
    // error bound above the half, which would give that base again, so the half is not remeshed.
    ASSERT_EQ(meshes.size(), search == "on" ? 3u : 1u);
    if (search == "on") {
      const int levels = meshes[0]["levels"];
      const uint32_t base = meshes[0]["base_vertices"];
      EXPECT_EQ(meshes[1]["levels"].get<int>(), levels + 1);
      EXPECT_GE(2 * meshes[1]["base_vertices"].get<uint32_t>(), base);
      EXPECT_EQ(meshes[2]["levels"].get<int>(), levels);
      EXPECT_EQ(meshes[2]["base_vertices"].get<uint32_t>(), 2 * base);  // no bound: met
    }
    EXPECT_EQ(meshes[0]["base_vertices"], j["sr"]["base_vertices"]);
    double best_floor = -1;
    for (const auto& m : meshes)
      best_floor = std::max(best_floor, m["floor_psnr_db"].get<double>());
    EXPECT_DOUBLE_EQ(j["floor"]["psnr_db"].get<double>(), best_floor);
    size_t rows = 0;
    for (const auto& row : j["rows"]) {
      if (row["codec"] != "srwave") continue;
      ++rows;
      const bool listed = std::any_of(meshes.begin(), meshes.end(), [&](const auto& m) {
        return m["base_vertices"] == row["base_vertices"] && m["levels"] == row["levels"];
      });
      EXPECT_TRUE(listed) << row.dump();
      if (search == "off") {
        EXPECT_EQ(row["base_vertices"], meshes[0]["base_vertices"]);
      } else if (row["param"] == "4") {
        EXPECT_EQ(row["base_vertices"], meshes[1]["base_vertices"]);
      } else {  // 16 bits per input vertex and the whole stream: the larger base's higher floor
        EXPECT_EQ(row["base_vertices"], meshes[2]["base_vertices"]) << row.dump();
      }
    }
    EXPECT_EQ(rows, search == "on" ? 3u : 2u);
    EXPECT_EQ(j["skipped"].size(), search == "on" ? 0u : 1u);
  }
  // Every rate below every SR mesh's fixed part: a usage error naming the budget.
  const auto none = run_cli({"rd", testing::sample_mesh("elephant.off"), "--bpv", "0.5,1",
                             "--clusters", "1", "--samples", "20000", "-o", csv});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_TRUE(one_line_error(none.err.substr(none.err.rfind("srwave: ", none.err.size() - 2))))
      << none.err;
  EXPECT_NE(none.err.find("below the"), std::string::npos) << none.err;
}

TEST(RdCli, RemeshFlagRemeshesAnSrInput) {
  const std::string csv = temp_dir() + "/rd.csv";
  const auto r =
      run_cli({"rd", sr_sphere_file(), "--remesh", "always", "--levels", "3", "--base-vertices",
               "100", "--bpv", "4", "--samples", "20000", "-o", csv, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["input"]["remeshed"].get<bool>());
  EXPECT_EQ(j["sr"]["levels"].get<int>(), 3);
  EXPECT_GT(j["floor"]["psnr_db"].get<double>(), 40);  // finite: the SR mesh is a new surface
}

// --transform reaches every srwave point: the JSON rows name the transform coded, the text
// lists auto's choices, and each auto point is the lifted or the plain run's at that rate.
TEST(RdCli, TransformOptionReachesEveryPoint) {
  const std::string dir = temp_dir();
  std::map<std::string, nlohmann::json> rows;
  for (const char* t : {"lifted", "butterfly", "auto"}) {
    const auto r = run_cli({"rd", sr_sphere_file(), "--bpv", "1,4", "--full", "--transform", t,
                            "--samples", "20000", "-o", dir + "/rd-" + t + ".csv", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    rows[t] = nlohmann::json::parse(r.out)["rows"];
    ASSERT_EQ(rows[t].size(), 3u) << t;
  }
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(rows["lifted"][i]["transform"], "lifted butterfly");
    EXPECT_EQ(rows["butterfly"][i]["transform"], "butterfly");
    const nlohmann::json& a = rows["auto"][i];
    const std::string kept = a["transform"] == "butterfly" ? "butterfly" : "lifted";
    EXPECT_EQ(a["bytes"], rows[kept][i]["bytes"]) << i;
    EXPECT_EQ(a["psnr_sr_db"], rows[kept][i]["psnr_sr_db"]) << i;
  }
  const auto text = run_cli({"rd", sr_sphere_file(), "--bpv", "1", "--transform", "auto",
                             "--samples", "20000", "-o", dir + "/rd-text.csv"});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("transform chosen (--transform auto): 1: "), std::string::npos);
}

TEST(RdCli, BadRateListsAreUsageErrors) {
  const std::string csv = temp_dir() + "/rd.csv";
  for (const char* list : {"1,x", "1,,2", "-1", "0", "2,", "nan"}) {
    const auto r = run_cli({"rd", sr_sphere_file(), "--bpv", list, "-o", csv});
    EXPECT_EQ(r.exit_code, 2) << list;
    EXPECT_TRUE(one_line_error(r.err)) << r.err;
    EXPECT_NE(r.err.find("--bpv"), std::string::npos) << r.err;
  }
  const auto r = run_cli({"rd", sr_sphere_file(), "--draco", "--draco-bits", "8.5", "-o", csv});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  EXPECT_FALSE(std::filesystem::exists(csv));
}

TEST(RdCli, MissingInputIsBadData) {
  const std::string dir = temp_dir();
  const auto r = run_cli({"rd", dir + "/missing.off", "-o", dir + "/rd.csv"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(one_line_error(r.err)) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/rd.csv"));
}

}  // namespace
}  // namespace srwave
