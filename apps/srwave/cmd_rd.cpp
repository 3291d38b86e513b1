// srwave rd IN [--bpv LIST] [--draco [--draco-bits LIST]] -o RD.csv [--plot RD.png] [--json]
//
// Rate-distortion curve of srwave (encode at each budget, decode the file, measure) and, with
// --draco, of Draco on the original input, measured the same way in the same run.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "codec_cli.h"
#include "commands.h"
#include "rd_report.h"
#include "sr_input.h"
#include "srwave/draco_mesh.h"
#include "srwave/file_util.h"
#include "srwave/mesh_codec.h"
#include "srwave/metrics.h"

namespace srwave::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct RdArgs : CodecArgs {
  std::string output, plot;
  std::string bpv = "0.25,0.5,1,2,4,8", draco_bits = "6,7,8,9,10,11,12,13,14";
  bool draco = false, full = false, json = false;
  size_t samples = 0;
};

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

Error usage(std::string message) {
  return make_error(ErrorCode::kInvalidArgument, std::move(message));
}

// "a,b,c" -> numbers in [lo, hi] (integers when `integer`), sorted, without repeats.
Result<std::vector<double>> parse_list(const std::string& option, const std::string& text,
                                       double lo, double hi, bool integer) {
  const std::string expected =
      integer ? fmt::format("integers in [{}, {}]", lo, hi) : std::string("positive numbers");
  auto bad = [&](const std::string& item) {
    return usage(
        fmt::format("{}: expected a comma-separated list of {}, got '{}'", option, expected, item));
  };
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(x) || x < lo ||
        x > hi || (integer && x != std::floor(x)) || (!integer && !(x > 0)))
      return bad(item);
    values.push_back(x);
  }
  if (values.empty() || text.back() == ',') return bad(text);
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  return values;
}

int run_rd(const RdArgs& a) {
  auto bpv_list = parse_list("--bpv", a.bpv, 0, 1e6, false);
  if (!bpv_list) return report_error(bpv_list.error());
  auto bits_list = parse_list("--draco-bits", a.draco_bits, 1, 24, true);
  if (!bits_list) return report_error(bits_list.error());
  auto loaded = load_codec_input(a, /*searched=*/true);
  if (!loaded) return report_error(loaded.error());
  const SrInput* in = &loaded->sr;
  const TriMesh& input = in->original;
  const double vertices = double(input.vertex_count());
  const std::vector<SrMesh>& sr_meshes = in->sr_meshes;  // the SR mesh, then the base search's
  size_t largest = input.face_count();
  for (const SrMesh& sr : sr_meshes)
    largest = std::max<size_t>(largest, sr.hierarchy.face_count.back());

  // One sample count for every measurement of the run: the metrics default for the largest of
  // the input and the SR meshes, at most kLargeOutputSamples.
  DistanceOptions metric;
  metric.threads = a.threads;
  metric.samples = a.samples;
  if (metric.samples == 0)
    metric.samples = std::min(kLargeOutputSamples,
                              std::max(kMinDefaultSamples, kDefaultSamplesPerFace * largest));
  // Every measure is against the input: its index once.
  auto input_index = SurfaceIndex::build(input, "REF");  // named as surface_distance names it
  if (!input_index)
    return report_error(
        make_error(input_index.error().code, a.input + ": " + input_index.error().message));
  auto measure = [&](const TriMesh& test, RdPoint& p) -> Status {
    auto d = surface_distance(input, *input_index, test, metric);
    if (!d)
      return make_error(d.error().code,
                        fmt::format("{}: {} {}: {}", a.input, p.codec, p.param, d.error().message));
    p.psnr_input = d->psnr_db;
    p.hausdorff_rel = d->hausdorff_relative;
    return Ok{};
  };
  // The floor no rate can beat: the SR mesh nearest the input.
  std::vector<double> floors;
  DistanceReport floor;
  for (const SrMesh& sr : sr_meshes) {
    auto report =
        surface_distance(input, *input_index, finest_mesh(sr.hierarchy, sr.positions), metric);
    if (!report)
      return report_error(
          make_error(report.error().code, a.input + ": SR mesh: " + report.error().message));
    floors.push_back(report->psnr_db);
    if (floors.size() == 1 || report->psnr_db > floor.psnr_db) floor = std::move(report.value());
  }
  EncodeOptions o = loaded->encode;
  DecodeOptions decode_options;
  decode_options.threads = a.threads;

  std::vector<RdPoint> points;
  std::vector<std::string> skipped;
  std::optional<Error> last_skip;
  std::vector<std::optional<double>> rates(bpv_list->begin(), bpv_list->end());
  if (a.full) rates.push_back(std::nullopt);
  for (const std::optional<double>& rate : rates) {
    RdPoint p;
    p.codec = "srwave";
    p.param = rate ? fmt::format("{}", *rate) : "full";
    o.max_bytes = rate ? static_cast<uint64_t>(std::floor(*rate * vertices / 8)) : 0;
    if (rate && o.max_bytes == 0) o.max_bytes = 1;
    auto t = Clock::now();
    // encode's choice: its measure (base_search_metric), not the run's
    auto best = encode_best(*in, o, base_search_metric(a.threads), &*input_index);
    p.encode_s = since(t);
    if (!best && best.error().code == ErrorCode::kBudgetTooSmall) {
      // A budget below the fixed part of the file: that rate has no point.
      const std::string note = fmt::format("--bpv {}: {}", p.param, best.error().message);
      if (!a.json) std::fprintf(stderr, "srwave: note: skipped %s\n", note.c_str());
      skipped.push_back(note);
      last_skip = make_error(ErrorCode::kBudgetTooSmall, a.input + ": " + note);
      continue;
    }
    if (!best)
      return report_error(make_error(best.error().code, a.input + ": " + best.error().message));
    const EncodedMesh* encoded = &best->encoded;
    p.base_vertices = encoded->hierarchy.base_vertex_count();
    p.levels = encoded->hierarchy.levels();
    const std::span<const uint8_t> file(reinterpret_cast<const uint8_t*>(encoded->file.data()),
                                        encoded->file.size());
    t = Clock::now();
    auto decoded = decode_mesh(file, decode_options, a.input + " (encoded)");
    p.decode_s = since(t);
    if (!decoded) return report_error(decoded.error());
    if (decoded->positions.size() != encoded->sr_positions.size())
      return report_error(
          make_error(ErrorCode::kCorrupt,
                     fmt::format("{}: the decoder returned {} vertices, the encoder {}", a.input,
                                 decoded->positions.size(), encoded->sr_positions.size())));
    p.bytes = encoded->file.size();
    p.lifted = encoded->lifted;
    p.bpv = 8.0 * double(p.bytes) / vertices;
    p.psnr_sr = vertex_psnr_db(encoded->sr_positions, decoded->positions);
    double deviation = 0;
    for (size_t v = 0; v < decoded->positions.size(); ++v)
      deviation = std::max(deviation, norm(decoded->positions[v] - encoded->reconstruction[v]));
    p.decode_deviation = deviation / floor.bbox_diagonal;
    if (Status s = measure(decoded->mesh(), p); !s) return report_error(s.error());
    points.push_back(std::move(p));
  }
  if (points.empty()) return report_error(*last_skip);

  if (a.draco) {
    for (double bits : *bits_list) {
      RdPoint p;
      p.codec = "draco";
      p.param = fmt::format("{}", int(bits));
      DracoOptions d;
      d.position_bits = int(bits);
      d.speed = 0;
      d.preserve_order = false;
      auto t = Clock::now();
      auto bytes = draco_encode(input, d);
      p.encode_s = since(t);
      if (!bytes)
        return report_error(make_error(
            bytes.error().code,
            fmt::format("{}: Draco {} bits: {}", a.input, p.param, bytes.error().message)));
      t = Clock::now();
      auto mesh = draco_decode(*bytes);
      p.decode_s = since(t);
      if (!mesh)
        return report_error(make_error(
            mesh.error().code,
            fmt::format("{}: Draco {} bits: {}", a.input, p.param, mesh.error().message)));
      p.bytes = bytes->size();
      p.bpv = 8.0 * double(p.bytes) / vertices;
      if (Status s = measure(*mesh, p); !s) return report_error(s.error());
      points.push_back(std::move(p));
    }
  }

  std::vector<const RdPoint*> curve;
  for (const RdPoint& p : points)
    if (p.codec == "srwave") curve.push_back(&p);
  std::sort(curve.begin(), curve.end(),
            [](const RdPoint* x, const RdPoint* y) { return x->bytes < y->bytes; });
  std::vector<Match> matches;
  for (const RdPoint& p : points) {
    if (p.codec != "draco") continue;
    Match m;
    m.draco = &p;
    if (p.param == "8") m.target_ratio = 1.0 / 3;
    if (p.param == "10") m.target_ratio = 2.0 / 3;
    find_crossing(curve, m);
    m.floor_limited = !m.reached && p.psnr_input > floor.psnr_db;
    matches.push_back(m);
  }

  if (Status s = write_file_atomically(a.output, rd_csv(points, floor)); !s)
    return report_error(s.error());
  if (!a.plot.empty()) {
    const std::string title = fmt::format(
        "{}: {} vertices, SR {} vertices", std::filesystem::path(a.input).filename().string(),
        input.vertex_count(), in->sr().hierarchy.total_vertex_count());
    if (Status s = write_plot(a.plot, title, points, floor.psnr_db); !s)
      return report_error(s.error());
  }

  if (a.json) {
    nlohmann::json rows = nlohmann::json::array(), compare = nlohmann::json::array();
    for (const RdPoint& p : points) {
      nlohmann::json r = {{"codec", p.codec},
                          {"param", p.param},
                          {"bytes", p.bytes},
                          {"bpv", p.bpv},
                          {"psnr_input_db", finite_or_null(p.psnr_input)},
                          {"hausdorff_rel", p.hausdorff_rel},
                          {"encode_s", p.encode_s},
                          {"decode_s", p.decode_s}};
      if (p.codec == "srwave") {
        r["psnr_sr_db"] = finite_or_null(p.psnr_sr);
        r["decode_deviation_rel"] = p.decode_deviation;
        r["transform"] = transform_name(p.lifted);
        r["base_vertices"] = p.base_vertices;
        r["levels"] = p.levels;
      }
      rows.push_back(std::move(r));
    }
    for (const Match& m : matches) compare.push_back(match_json(m));
    nlohmann::json search = nlohmann::json::array();  // the SR meshes the rates chose from
    for (size_t i = 0; i < sr_meshes.size(); ++i)
      search.push_back({{"base_vertices", sr_meshes[i].hierarchy.base_vertex_count()},
                        {"levels", sr_meshes[i].hierarchy.levels()},
                        {"vertices", sr_meshes[i].hierarchy.total_vertex_count()},
                        {"floor_psnr_db", finite_or_null(floors[i])}});
    nlohmann::json j = {
        {"input",
         {{"path", a.input},
          {"vertices", input.vertex_count()},
          {"faces", input.face_count()},
          {"remeshed", in->remeshed}}},
        {"sr",
         {{"levels", in->sr().hierarchy.levels()},
          {"base_vertices", in->sr().hierarchy.base_vertex_count()},
          {"vertices", in->sr().hierarchy.total_vertex_count()}}},
        {"floor",
         {{"psnr_db", finite_or_null(floor.psnr_db)}, {"hausdorff_rel", floor.hausdorff_relative}}},
        {"base_search", search},
        {"samples", metric.samples},
        {"rows", rows},
        {"skipped", skipped},
        {"comparison", compare},
        {"csv", a.output},
        {"plot", a.plot.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.plot)},
        {"seconds",
         {{"read", in->seconds_read},
          {"detect", in->seconds_detect},
          {"remesh", in->seconds_remesh}}}};
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("{}: {} vertices; SR mesh {} vertices, {} levels{}\n", a.input, input.vertex_count(),
             in->sr().hierarchy.total_vertex_count(), in->sr().hierarchy.levels(),
             in->remeshed ? fmt::format(" (remeshed in {:.2f} s)", in->seconds_remesh) : "");
  if (sr_meshes.size() > 1) {
    std::string tried;
    for (size_t i = 0; i < sr_meshes.size(); ++i)
      tried += fmt::format("{}{} base vertices at {} levels (floor {:.2f} dB)", i ? ", " : "",
                           sr_meshes[i].hierarchy.base_vertex_count(),
                           sr_meshes[i].hierarchy.levels(), floors[i]);
    fmt::print("base search: {}\n", tried);
  }
  fmt::print(
      "remeshing floor: SR mesh against the input PSNR {:.2f} dB, Hausdorff {:.4f} % of "
      "the diagonal{}\n",
      floor.psnr_db, 100 * floor.hausdorff_relative,
      sr_meshes.size() > 1 ? " (the nearest one)" : "");
  fmt::print("{:<7} {:>6} {:>9} {:>8} {:>13} {:>10} {:>11} {:>9} {:>9}\n", "codec", "param",
             "bytes", "bpv", "PSNR/input dB", "PSNR/SR dB", "Hausdorff %", "encode s", "decode s");
  for (const RdPoint& p : points)
    fmt::print("{:<7} {:>6} {:>9} {:>8.3f} {:>13.2f} {:>10} {:>11.4f} {:>9.3f} {:>9.3f}\n", p.codec,
               p.param, p.bytes, p.bpv, p.psnr_input, number(p.psnr_sr, 2), 100 * p.hausdorff_rel,
               p.encode_s, p.decode_s);
  if (o.transform == WaveletTransform::kAuto) {
    std::string chosen;
    for (const RdPoint& p : points)
      if (p.codec == "srwave")
        chosen +=
            fmt::format("{}{}: {}", chosen.empty() ? "" : ", ", p.param, transform_name(p.lifted));
    fmt::print("transform chosen (--transform auto): {}\n", chosen);
  }
  if (sr_meshes.size() > 1) {
    std::string chosen;
    for (const RdPoint& p : points)
      if (p.codec == "srwave")
        chosen += fmt::format("{}{}: {}/{}", chosen.empty() ? "" : ", ", p.param, p.base_vertices,
                              p.levels);
    fmt::print("SR mesh chosen (base vertices/levels; --base-search off: the first): {}\n", chosen);
  }
  for (const Match& m : matches)
    if (!std::isnan(m.target_ratio)) fmt::print("{}\n", match_text(m, floor.psnr_db));
  fmt::print("wrote {}{}\n", a.output, a.plot.empty() ? "" : " and " + a.plot);
  return kExitOk;
}

}  // namespace

void add_rd_command(CLI::App& app, CommandList& commands) {
  auto a = std::make_shared<RdArgs>();
  CLI::App* sub = app.add_subcommand(
      "rd", "Rate-distortion curve: encode, decode and measure at each rate (and Draco's)");
  sub->add_option("-o,--output", a->output, "output CSV")->required();
  add_codec_options(sub, a.get());
  sub->add_option("--bpv", a->bpv, "srwave rates, bits per input vertex, comma-separated")
      ->capture_default_str();
  sub->add_flag("--full", a->full,
                "also the whole stream (no budget; of the SR mesh whose whole stream comes "
                "nearest the input, as encode without a budget)");
  sub->add_flag("--draco", a->draco, "also Draco (Edgebreaker, speed 0) on the input");
  sub->add_option("--draco-bits", a->draco_bits,
                  "Draco quantisation bits (1 to 24), comma-separated")
      ->capture_default_str();
  sub->add_option("--plot", a->plot, "PNG plot of the curves (gnuplot)");
  sub->add_option("--samples", a->samples,
                  "area samples per direction of each distance [default: 10 per face of the "
                  "largest of the input and the SR meshes, 200000 to 2000000; the base search "
                  "chooses with 200000, as srwave encode does]")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--json", a->json, "print the report as JSON");
  commands.push_back({sub, [a] { return run_rd(*a); }});
}

}  // namespace srwave::cli
