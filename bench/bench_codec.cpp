// Throughput of the codec on a ~1.66M-vertex SR mesh, one thread: the embedded coefficient coder
// alone (entropy coding only) and the whole mesh codec (encode_mesh / decode_mesh of a .srw file
// at 4 bits per SR vertex), against Draco decoding the same SR mesh in the same run.
//
// Mesh (bench_mesh.h): the CGAL sample fandisk refined 4 times (lazy) with a small displacement
// (1e-3 of the diagonal), so no coefficient is zero. Coefficient benchmarks: Butterfly analysis,
// local frames, the step q searched so that the full stream is about 4 bits per SR vertex. Mesh
// benchmarks: encode_mesh with max_bytes = 4 V / 8 (V SR vertices; default options, and with the
// base mesh's quantisation fixed to 12 bits, a single encoding; each with the reconstruction, as
// by default, and without it: EncodeOptions::reconstruct = false), then decode_mesh of that file
// (entropy decoding, synthesis and the parsing before them: Draco base, hierarchy, segmentation,
// patch stencils). Draco: draco_encode of the finest SR mesh as a TriMesh (Edgebreaker, speed 0)
// at 14 and 11 position bits; only draco_decode is timed. BM_DecodeMeshUnitTangentWeight decodes
// the same budget coded with tangent weight 1 (what the default of 1/8 costs the decoder here),
// BM_DecodeMeshPlain with the plain Butterfly (no update pass);
// BM_DecodeRemeshed a real remeshed sample (armadillo, 5 levels, 631 810 SR vertices) at 4 bits
// per input vertex (the bpv of docs/rd.md) and per SR vertex. BM_EncodeMeshThreads/2 is the
// default encode on two threads (wall clock; the same bytes). BM_DecodeMeshProgressive decodes
// the bench file with a ProgressiveDecoder opened once (a streaming client's refinements).
//
// The executable allocates with jemalloc on 2 MiB pages (apps/allocator), so Draco and srwave
// pay the same for fresh memory; with glibc, Draco's 4 KiB page faults doubled its decode time
// on the development VM.
//
// Items are SR vertices (so items/s = SR vertices per CPU second). After the runs the binary
// prints, from wall-clock medians (the decoder's phase timers are wall clock), the mesh
// decoder's SR vertices/s for the whole decode_mesh and for its entropy decoding + synthesis
// alone (the target: at least 10 M per core), and both against Draco's (target: at
// least 2).
//
//   ./build/bench/bench_codec --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//   ./build/bench/bench_codec --benchmark_filter='Mesh|Draco' --benchmark_repetitions=5
//
// The console reporter is built in (it prints the ratios); use --benchmark_out=FILE
// --benchmark_out_format=json for machine-readable results.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <random>
#include <string>

#include "bench_mesh.h"
#include "codec/arithmetic_coder.h"
#include "srwave/codec.h"
#include "srwave/draco_mesh.h"
#include "srwave/hierarchy.h"
#include "srwave/mesh_codec.h"
#include "srwave/mesh_io.h"
#include "srwave/metrics.h"
#include "srwave/remesh.h"
#include "srwave/wavelet.h"

namespace {

using namespace srwave;

constexpr int kLevels = 4;
constexpr double kTargetBpv = 4.0;

const bench::BenchMesh& sr_mesh() {
  static const bench::BenchMesh m = bench::fandisk_sr(kLevels);
  return m;
}

struct Fixture {
  uint64_t sr_vertices = 0;
  CoefficientTree tree;
  std::vector<Vec3d> coefficients;
  QuantizerOptions quantizer;
  EncodedCoefficients encoded;
  double bpv = 0;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    const bench::BenchMesh& mesh = sr_mesh();
    const SrHierarchy* h = &mesh.hierarchy;
    const std::vector<Vec3d>& positions = mesh.positions;
    const double d = mesh.displacement;
    std::vector<Vec3d> data = positions;
    analyze(*h, build_stencils(*h, Predictor::kButterfly), data);
    x.sr_vertices = h->total_vertex_count();
    x.tree = coefficient_tree(*h);
    x.coefficients = local_coefficients(*h, positions, data);
    // Bisection on log q for the target rate.
    double lo = std::log(d * 1e-4), hi = std::log(d * 10);
    for (int it = 0; it < 14; ++it) {
      const double mid = 0.5 * (lo + hi);
      auto e = encode_coefficients(x.tree, x.coefficients, {.step = std::exp(mid)});
      const double bpv = 8.0 * e->bytes.size() / x.sr_vertices;
      (bpv > kTargetBpv ? lo : hi) = mid;
    }
    x.quantizer.step = std::exp(hi);
    x.encoded = std::move(encode_coefficients(x.tree, x.coefficients, x.quantizer).value());
    x.bpv = 8.0 * x.encoded.bytes.size() / x.sr_vertices;
    return x;
  }();
  return f;
}

void set_counters(benchmark::State& state, const Fixture& f) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * f.sr_vertices));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * f.encoded.bytes.size()));
  state.counters["sr_vertices"] = static_cast<double>(f.sr_vertices);
  state.counters["bytes"] = static_cast<double>(f.encoded.bytes.size());
  state.counters["bpv"] = f.bpv;
  state.counters["planes"] = f.encoded.planes;
}

void BM_EncodeCoefficients(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    auto e = encode_coefficients(f.tree, f.coefficients, f.quantizer);
    benchmark::DoNotOptimize(e->bytes.data());
  }
  set_counters(state, f);
}
BENCHMARK(BM_EncodeCoefficients)->Unit(benchmark::kMillisecond);

void BM_DecodeCoefficients(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    auto d = decode_coefficients(f.tree, f.encoded.bytes, f.quantizer);
    if (!d || !d->complete) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(d->coefficients.data());
  }
  set_counters(state, f);
}
BENCHMARK(BM_DecodeCoefficients)->Unit(benchmark::kMillisecond);

// Decoding a prefix of half the stream (a coarser quantisation).
void BM_DecodeHalfPrefix(benchmark::State& state) {
  const Fixture& f = fixture();
  const auto half = std::span(f.encoded.bytes).first(f.encoded.bytes.size() / 2);
  for (auto _ : state) {
    auto d = decode_coefficients(f.tree, half, f.quantizer);
    benchmark::DoNotOptimize(d->coefficients.data());
  }
  set_counters(state, f);
}
BENCHMARK(BM_DecodeHalfPrefix)->Unit(benchmark::kMillisecond);

// ---- The arithmetic decoder alone: its branching and its masked path ----

// 10 M random bits with P(1) = range(0) / 1000 over four models, decoded by decode_fast
// (range(1) = 0) or decode_fast_unpredictable (1): the cost of a decision whose outcome the
// branch predictor cannot guess (docs/codec.md, "Two decoding paths, the same bits").
void BM_DecodeBits(benchmark::State& state) {
  using codec::ArithmeticDecoder;
  const double p1 = static_cast<double>(state.range(0)) / 1000;
  const bool masked = state.range(1) != 0;
  constexpr size_t kBits = 10'000'000;
  std::mt19937 rng(1);
  std::bernoulli_distribution coin(p1);
  codec::ArithmeticEncoder encoder;
  codec::BitModel models[4];
  for (size_t i = 0; i < kBits; ++i) encoder.encode(coin(rng), models[i & 3]);
  std::vector<uint8_t> bytes = encoder.finish();
  bytes.resize(bytes.size() + 4);  // the code register reads ahead
  for (auto _ : state) {
    const ArithmeticDecoder start(bytes);
    uint32_t range = start.range(), code = start.code();
    uint64_t pos = start.bytes_read();
    codec::BitModel m[4];
    uint64_t ones = 0;
    for (size_t i = 0; i < kBits; ++i)
      ones += masked ? ArithmeticDecoder::decode_fast_unpredictable(range, code, pos, bytes.data(),
                                                                    m[i & 3])
                     : ArithmeticDecoder::decode_fast(range, code, pos, bytes.data(), m[i & 3]);
    benchmark::DoNotOptimize(ones);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBits));
  state.SetLabel(masked ? "masked" : "branching");
}
BENCHMARK(BM_DecodeBits)->ArgsProduct({{500, 250, 50}, {0, 1}})->Unit(benchmark::kMillisecond);

// ---- The whole mesh codec, one thread ----

EncodeOptions mesh_encode_options() {
  EncodeOptions o;
  o.max_bytes = static_cast<uint64_t>(kTargetBpv * sr_mesh().hierarchy.total_vertex_count() / 8);
  o.threads = 1;
  // Pinned: the automatic choice finds no creases here, but the file must not follow it.
  o.crease_angle_degrees = 0;
  return o;
}

double psnr(std::span<const Vec3d> a, std::span<const Vec3d> b) {
  return vertex_psnr_db(b, a);
}

struct MeshFixture {
  uint64_t sr_vertices = 0;
  std::string file;  // the .srw at 4 bits per SR vertex
  double bpv = 0, psnr = 0;
};

// The file of the default options (two clusters: several streams, the lifted Butterfly stream
// by stream, container version 8), or with the tangential components weighted like the normal
// ones (as before container version 3), or with the plain Butterfly (`--no-update`).
enum class FileKind { kDefault, kUnitTangentWeight, kPlain };
const MeshFixture& mesh_fixture(FileKind kind = FileKind::kDefault) {
  static std::map<FileKind, MeshFixture> fixtures;
  auto it = fixtures.find(kind);
  if (it != fixtures.end()) return it->second;
  const MeshFixture f = [&] {
    const bench::BenchMesh& mesh = sr_mesh();
    MeshFixture x;
    x.sr_vertices = mesh.hierarchy.total_vertex_count();
    EncodeOptions o = mesh_encode_options();
    if (kind == FileKind::kUnitTangentWeight) o.tangent_weight = 1;
    if (kind == FileKind::kPlain) o.transform = WaveletTransform::kButterfly;
    auto e = encode_mesh(mesh.hierarchy, mesh.positions, o);
    if (!e) {
      std::fprintf(stderr, "encode_mesh: %s\n", e.error().message.c_str());
      std::exit(1);
    }
    x.file = std::move(e->file);
    x.bpv = 8.0 * x.file.size() / x.sr_vertices;
    x.psnr = psnr(e->reconstruction, e->sr_positions);
    return x;
  }();
  return fixtures.emplace(kind, f).first->second;
}

void set_mesh_counters(benchmark::State& state, const MeshFixture& f) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * f.sr_vertices));
  state.counters["sr_vertices"] = static_cast<double>(f.sr_vertices);
  state.counters["bytes"] = static_cast<double>(f.file.size());
  state.counters["bpv"] = f.bpv;
  state.counters["psnr"] = f.psnr;
}

// Arg: base_position_bits. 0, the default: the encoder picks the base mesh's bits itself (one
// encoding when its first guess is the choice, else the coefficients are coded once more);
// 12: fixed, one encoding. `reconstruct`: EncodeOptions::reconstruct (false: the file alone, as
// a caller that only writes it; the same bytes).
// `threads`: EncodeOptions::threads (the same bytes for any count).
void encode_mesh_benchmark(benchmark::State& state, bool reconstruct, int base_bits,
                           int threads = 1) {
  const bench::BenchMesh& mesh = sr_mesh();
  MeshFixture f = mesh_fixture();
  EncodeOptions o = mesh_encode_options();
  o.base_position_bits = base_bits;
  o.threads = threads;
  o.reconstruct = reconstruct;
  EncodedMesh::Seconds sum;
  std::optional<EncodedMesh> last;
  for (auto _ : state) {
    auto e = encode_mesh(mesh.hierarchy, mesh.positions, o);
    if (!e || (o.base_position_bits == 0 && e->file != f.file)) {
      state.SkipWithError("encode failed or not deterministic");
      break;
    }
    sum.base += e->seconds.base;
    sum.segment += e->seconds.segment;
    sum.analyze += e->seconds.analyze;
    sum.entropy += e->seconds.entropy;
    sum.allocate += e->seconds.allocate;
    benchmark::DoNotOptimize(e->file.data());
    last = std::move(e.value());  // frees the previous result (timed, as a caller's would be)
  }
  if (last && o.base_position_bits != 0) {  // this variant's own figures
    f.bpv = 8.0 * last->file.size() / f.sr_vertices;
    if (reconstruct) {
      f.psnr = psnr(last->reconstruction, last->sr_positions);
    } else {  // untimed: what the file decodes to
      const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(last->file.data()),
                                           last->file.size());
      auto d = decode_mesh(bytes, {}, "bench");
      if (!d || d->positions.size() != f.sr_vertices) {
        state.SkipWithError("decode failed");
        return;
      }
      f.psnr = psnr(d->positions, last->sr_positions);
    }
  }
  set_mesh_counters(state, f);
  // Bytes entropy coded in all (a budgeted encoder stops each stream past its cut).
  if (last) {
    uint64_t coded = 0;
    for (const StreamSummary& s : last->streams) coded += s.full_bytes;
    state.counters["coded_stream_bytes"] = static_cast<double>(coded);
  }
  // Where the time goes (wall milliseconds per encode_mesh call).
  const auto per_encode = benchmark::Counter::kAvgIterations;
  state.counters["ms_base"] = benchmark::Counter(1e3 * sum.base, per_encode);
  state.counters["ms_segment"] = benchmark::Counter(1e3 * sum.segment, per_encode);
  state.counters["ms_analyze"] = benchmark::Counter(1e3 * sum.analyze, per_encode);
  state.counters["ms_entropy"] = benchmark::Counter(1e3 * sum.entropy, per_encode);
  state.counters["ms_allocate"] = benchmark::Counter(1e3 * sum.allocate, per_encode);
}
void BM_EncodeMesh(benchmark::State& state) {
  encode_mesh_benchmark(state, true, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_EncodeMesh)->Arg(0)->Arg(12)->Unit(benchmark::kMillisecond);

void BM_EncodeMeshNoReconstruction(benchmark::State& state) {
  encode_mesh_benchmark(state, false, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_EncodeMeshNoReconstruction)->Arg(0)->Arg(12)->Unit(benchmark::kMillisecond);

// The default encode (automatic base bits, with the reconstruction) on `Arg` threads: wall
// clock, as the worker threads' CPU time is not the calling thread's.
void BM_EncodeMeshThreads(benchmark::State& state) {
  encode_mesh_benchmark(state, true, 0, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_EncodeMeshThreads)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// Decodes `file` once per iteration (one thread): SR vertices as items, and where the time goes
// (wall milliseconds per decode).
void time_decodes(benchmark::State& state, const std::string& file, uint64_t sr_vertices) {
  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(file.data()), file.size());
  DecodeOptions o;
  o.threads = 1;
  double parse = 0, entropy = 0, synthesis = 0;
  for (auto _ : state) {
    auto d = decode_mesh(bytes, o, "bench");
    if (!d || d->positions.size() != sr_vertices) {
      state.SkipWithError("decode failed");
      break;
    }
    parse += d->seconds.parse;
    entropy += d->seconds.entropy;
    synthesis += d->seconds.synthesis;
    benchmark::DoNotOptimize(d->positions.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * sr_vertices));
  state.counters["sr_vertices"] = static_cast<double>(sr_vertices);
  state.counters["bytes"] = static_cast<double>(file.size());
  const auto per_decode = benchmark::Counter::kAvgIterations;
  state.counters["ms_parse"] = benchmark::Counter(1e3 * parse, per_decode);
  state.counters["ms_entropy"] = benchmark::Counter(1e3 * entropy, per_decode);
  state.counters["ms_synthesis"] = benchmark::Counter(1e3 * synthesis, per_decode);
  // The part the 10 M SR vertices/s target is about (the reporter turns it into a rate).
  state.counters["ms_entropy_synthesis"] =
      benchmark::Counter(1e3 * (entropy + synthesis), per_decode);
}

void decode_mesh_benchmark(benchmark::State& state, FileKind kind) {
  const MeshFixture& f = mesh_fixture(kind);
  time_decodes(state, f.file, f.sr_vertices);
  state.counters["bpv"] = f.bpv;
  state.counters["psnr"] = f.psnr;
}
void BM_DecodeMesh(benchmark::State& state) {
  decode_mesh_benchmark(state, FileKind::kDefault);
}
BENCHMARK(BM_DecodeMesh)->Unit(benchmark::kMillisecond);
// The same budget coded with --tangent-weight 1: what the default's tangent weight costs the
// decoder on this mesh, whose displacement is along z (tangential on most of it).
void BM_DecodeMeshUnitTangentWeight(benchmark::State& state) {
  decode_mesh_benchmark(state, FileKind::kUnitTangentWeight);
}
BENCHMARK(BM_DecodeMeshUnitTangentWeight)->Unit(benchmark::kMillisecond);
// The same budget with the plain Butterfly, whose synthesis has no update step (the lifted one
// adds a pass over each level's odd vertices).
void BM_DecodeMeshPlain(benchmark::State& state) {
  decode_mesh_benchmark(state, FileKind::kPlain);
}
BENCHMARK(BM_DecodeMeshPlain)->Unit(benchmark::kMillisecond);

// A streaming client's refinement: a ProgressiveDecoder opened once (untimed) decodes the whole
// file per iteration, so the parse of the model is not repeated.
void BM_DecodeMeshProgressive(benchmark::State& state) {
  const MeshFixture& f = mesh_fixture();
  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(f.file.data()),
                                       f.file.size());
  DecodeOptions o;
  o.threads = 1;
  auto decoder = ProgressiveDecoder::open(bytes, o, "bench");
  if (!decoder) {
    state.SkipWithError("open failed");
    return;
  }
  double entropy = 0, synthesis = 0;
  for (auto _ : state) {
    auto d = decoder->decode(bytes, o);
    if (!d || d->positions.size() != f.sr_vertices) {
      state.SkipWithError("decode failed");
      break;
    }
    entropy += d->seconds.entropy;
    synthesis += d->seconds.synthesis;
    benchmark::DoNotOptimize(d->positions.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * f.sr_vertices));
  state.counters["sr_vertices"] = static_cast<double>(f.sr_vertices);
  state.counters["ms_open"] = 1e3 * decoder->open_seconds();
  const auto per_decode = benchmark::Counter::kAvgIterations;
  state.counters["ms_entropy_synthesis"] =
      benchmark::Counter(1e3 * (entropy + synthesis), per_decode);
}
BENCHMARK(BM_DecodeMeshProgressive)->Unit(benchmark::kMillisecond);

// ---- A real remeshed sample: armadillo, `srwave remesh --levels 5` ----

// The CGAL armadillo (26002 vertices) remeshed with the default options and 5 levels: 631 810 SR
// vertices, the normal-mesh-like input the codec is made for (the bench mesh above has its
// displacement along z). Arg: the budget, 4 bits per *input* vertex (0; the bpv of docs/rd.md)
// or per SR vertex (1). Remeshing takes several seconds, once, untimed.
struct RemeshedFixture {
  uint64_t sr_vertices = 0;
  std::string file;
};

const RemeshedFixture& remeshed_fixture(int per_sr_vertex) {
  static std::map<int, RemeshedFixture> fixtures;
  static const RemeshResult mesh = [] {
    auto input = read_mesh(std::string(SRWAVE_SAMPLE_MESHES) + "/armadillo.off");
    RemeshOptions o;
    o.levels = 5;
    o.evaluate = false;
    o.crease_angle_degrees = 0;  // pinned (the automatic choice takes none on armadillo)
    auto r = input ? remesh(*input, o, "armadillo.off") : Result<RemeshResult>(input.error());
    if (!r) {
      std::fprintf(stderr, "remesh: %s\n", r.error().message.c_str());
      std::exit(1);
    }
    return std::move(r.value());
  }();
  static const uint32_t input_vertices = mesh.report.input_vertices;
  auto it = fixtures.find(per_sr_vertex);
  if (it != fixtures.end()) return it->second;
  RemeshedFixture f;
  f.sr_vertices = mesh.hierarchy.total_vertex_count();
  EncodeOptions o;
  o.max_bytes = kTargetBpv * (per_sr_vertex ? f.sr_vertices : input_vertices) / 8;
  o.reference_vertex_count = input_vertices;
  o.threads = 1;
  o.crease_angle_degrees = 0;
  auto e = encode_mesh(mesh.hierarchy, mesh.positions, o);
  if (!e) {
    std::fprintf(stderr, "encode_mesh: %s\n", e.error().message.c_str());
    std::exit(1);
  }
  f.file = std::move(e->file);
  return fixtures.emplace(per_sr_vertex, std::move(f)).first->second;
}

void BM_DecodeRemeshed(benchmark::State& state) {
  const RemeshedFixture& f = remeshed_fixture(static_cast<int>(state.range(0)));
  time_decodes(state, f.file, f.sr_vertices);
}
BENCHMARK(BM_DecodeRemeshed)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// ---- Peer: Draco on the same SR mesh ----

struct DracoStream {
  std::vector<uint8_t> bytes;
  uint64_t vertices = 0;  // what Draco decodes (Edgebreaker keeps the count on this mesh)
};

const DracoStream& draco_stream(int bits) {
  static std::map<int, DracoStream> streams;
  auto it = streams.find(bits);
  if (it != streams.end()) return it->second;
  const bench::BenchMesh& mesh = sr_mesh();
  const TriMesh flat = finest_mesh(mesh.hierarchy, mesh.positions);
  auto bytes = draco_encode(flat, {.position_bits = bits, .speed = 0});
  auto decoded = bytes ? draco_decode(*bytes) : Result<TriMesh>(bytes.error());
  if (!decoded) {
    std::fprintf(stderr, "draco: %s\n", decoded.error().message.c_str());
    std::exit(1);
  }
  DracoStream s{std::move(bytes.value()), decoded->vertex_count()};
  return streams.emplace(bits, std::move(s)).first->second;
}

void BM_DracoDecode(benchmark::State& state) {
  const int bits = static_cast<int>(state.range(0));
  const DracoStream& s = draco_stream(bits);
  const uint64_t sr_vertices = sr_mesh().hierarchy.total_vertex_count();
  for (auto _ : state) {
    auto d = draco_decode(s.bytes);
    if (!d) {
      state.SkipWithError("draco_decode failed");
      break;
    }
    benchmark::DoNotOptimize(d->positions.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * sr_vertices));
  state.counters["sr_vertices"] = static_cast<double>(sr_vertices);
  state.counters["decoded_vertices"] = static_cast<double>(s.vertices);
  state.counters["bytes"] = static_cast<double>(s.bytes.size());
  state.counters["bpv"] = 8.0 * s.bytes.size() / sr_vertices;
  state.counters["position_bits"] = bits;
}
BENCHMARK(BM_DracoDecode)->Arg(14)->Arg(11)->Unit(benchmark::kMillisecond);

// The console reporter plus the ratios of items/s of the mesh decoder to Draco's, from the
// medians when the runs were repeated (else the median of the single runs).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      std::string name = r.run_name.function_name;
      if (!r.run_name.args.empty()) name += "/" + r.run_name.args;
      auto keep = [&](const std::string& key, double value) {
        if (r.run_type == Run::RT_Aggregate) {
          if (r.aggregate_name == "median") rates_[key].median = value;
        } else {
          rates_[key].runs.push_back(value);
        }
      };
      // Rates from wall-clock time, as the decoder's phase timers are: SR vertices over the
      // (median) wall milliseconds of the whole call, and of entropy decoding + synthesis.
      auto vertices = r.counters.find("sr_vertices");
      if (vertices == r.counters.end() || r.time_unit != benchmark::kMillisecond) continue;
      const double wall_ms = r.GetAdjustedRealTime();
      if (wall_ms > 0) keep(name, vertices->second.value / (1e-3 * wall_ms));
      auto ms = r.counters.find("ms_entropy_synthesis");
      if (ms != r.counters.end() && ms->second.value > 0)
        keep(name + "#entropy_synthesis", vertices->second.value / (1e-3 * ms->second.value));
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const double decode = rate("BM_DecodeMesh");
    const double core = rate("BM_DecodeMesh#entropy_synthesis");
    if (decode > 0)
      std::printf("decode_mesh, whole (parse + entropy + synthesis): %.2f M SR vertices/s (wall)\n",
                  decode * 1e-6);
    if (core > 0)
      std::printf(
          "decode_mesh, entropy decoding + synthesis: %.2f M SR vertices/s (target >= 10)\n",
          core * 1e-6);
    for (const char* arg : {"0", "1"}) {
      const double r = rate(std::string("BM_DecodeRemeshed/") + arg + "#entropy_synthesis");
      if (r > 0)
        std::printf(
            "decode_mesh of armadillo remeshed (5 levels) at 4 bits per %s vertex, entropy "
            "decoding + synthesis: %.2f M SR vertices/s\n",
            arg[0] == '0' ? "input" : "SR", r * 1e-6);
    }
    const double unit = rate("BM_DecodeMeshUnitTangentWeight#entropy_synthesis");
    if (unit > 0)
      std::printf(
          "decode_mesh of the --tangent-weight 1 file, entropy decoding + synthesis: %.2f M SR "
          "vertices/s\n",
          unit * 1e-6);
    for (const char* bits : {"0", "12"})
      for (bool reconstruct : {true, false}) {
        const std::string variant =
            std::string(reconstruct ? "BM_EncodeMesh/" : "BM_EncodeMeshNoReconstruction/") + bits;
        const double encode = rate(variant);
        if (encode > 0)
          std::printf("encode_mesh (%s, %s): %.2f M SR vertices/s (wall; target >= 2)\n",
                      variant.c_str(),
                      reconstruct ? "with the reconstruction" : "file only, no reconstruction",
                      encode * 1e-6);
      }
    const double progressive = rate("BM_DecodeMeshProgressive");
    if (progressive > 0)
      std::printf(
          "ProgressiveDecoder::decode (model parsed once), whole call: %.2f M SR vertices/s\n",
          progressive * 1e-6);
    const double threaded = rate("BM_EncodeMeshThreads/2");
    if (threaded > 0)
      std::printf("encode_mesh (default, 2 threads): %.2f M SR vertices/s (wall; target >= 2)\n",
                  threaded * 1e-6);
    for (const char* peer : {"BM_DracoDecode/14", "BM_DracoDecode/11"}) {
      const double draco = rate(peer);
      if (draco <= 0) continue;
      if (decode > 0)
        std::printf("decode_mesh whole / %s: %.2f (Draco %.2f M vertices/s; target >= 2)\n", peer,
                    decode / draco, draco * 1e-6);
      if (progressive > 0)
        std::printf("ProgressiveDecoder::decode whole / %s: %.2f\n", peer, progressive / draco);
      if (core > 0)
        std::printf("decode_mesh entropy + synthesis / %s: %.2f (target >= 2)\n", peer,
                    core / draco);
    }
  }

 private:
  struct Rates {
    double median = 0;
    std::vector<double> runs;
  };
  double rate(const std::string& name) {
    auto it = rates_.find(name);
    if (it == rates_.end()) return 0;
    Rates& r = it->second;
    if (r.median > 0 || r.runs.empty()) return r.median;
    std::sort(r.runs.begin(), r.runs.end());
    const size_t n = r.runs.size();
    return n % 2 ? r.runs[n / 2] : 0.5 * (r.runs[n / 2 - 1] + r.runs[n / 2]);
  }
  std::map<std::string, Rates> rates_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
