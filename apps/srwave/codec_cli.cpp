// Helpers shared by the codec commands (codec_cli.h).
#include "codec_cli.h"
#include "commands.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <sstream>

#include "srwave/format.h"
#include "srwave/hierarchy.h"
#include "srwave/patch.h"
#include "srwave/segment.h"

namespace srwave::cli {

void add_codec_options(CLI::App* sub, CodecArgs* a) {
  sub->add_option("IN", a->input, "input mesh: SR (used as it is) or irregular manifold")
      ->required();
  sub->add_option("--border", a->border, "patch border rule: nopb, pb or pbsym")
      ->capture_default_str();
  sub->add_option("--clusters", a->clusters, "roughness clusters (K-means k)")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxClusters));
  sub->add_option("--segment-level", a->segment_level,
                  "coarse level segmented into patches [default: J - 3, at least 0]")
      ->check(CLI::Range(0, kMaxLevels - 1));
  sub->add_option("--quantization-bits", a->quantization_bits,
                  "quantisation floor: finest step = bbox diagonal / 2^bits")
      ->capture_default_str()
      ->check(CLI::Range(4, 24));
  sub->add_option("--base-bits", a->base_bits,
                  "Draco quantisation bits of the base mesh [default: automatic, 8 to 16 by the "
                  "rate allocation]")
      ->check(CLI::Range(4, 24));
  sub->add_option("--base-normal-bits", a->base_normal_bits,
                  "bits of the base vertices' normal refinement above Draco's grid [default: "
                  "automatic, 0 or round(log2(1 / tangent weight)) by the rate allocation]")
      ->check(CLI::Range(0, format::kMaxBaseNormalBits));
  sub->add_option("--tangent-weight", a->tangent_weight,
                  "weight of the tangential coefficient components against the normal one "
                  "(1: code them alike; smaller: the normal components first)")
      ->capture_default_str()
      ->check(CLI::Range(1.0 / 1024, 1.0));
  auto* transform =
      sub->add_option("--transform", a->transform,
                      "lifted: the lifted Butterfly, whose update step averages each coarser "
                      "level (within each patch's stream); butterfly: the plain one; auto: "
                      "both, keeping the file with the smaller error under a byte budget that "
                      "cuts a stream, else the smaller file (twice the encoding time)")
          ->capture_default_str()
          ->check(CLI::IsMember({"lifted", "butterfly", "auto"}));
  sub->add_flag("--no-update", a->no_update, "the plain Butterfly: --transform butterfly")
      ->excludes(transform);
  sub->add_option("--levels", a->levels, "remeshing: subdivision levels")
      ->check(CLI::Range(1, kMaxLevels));
  sub->add_option("--base-vertices", a->base_vertices,
                  "remeshing: base complex vertices [default: V / 64 of the input's V vertices "
                  "(at least 64, at most V / 4), doubled up to V / 4 while the base is farther "
                  "than 1.5 % of the bbox diagonal from an input vertex; unless --psnr, also a "
                  "quarter, a half and twice it, --base-search]")
      ->check(CLI::Range(4u, 1u << 24));
  sub->add_option("--base-max-error", a->base_max_error,
                  "remeshing: no base collapse may leave an input vertex farther than this from "
                  "the base, in % of the bbox diagonal (keeps thin parts; 0: no bound) [default: "
                  "none for the codec's base, unlike srwave remesh, whose automatic base size "
                  "takes 0.5; 0.5 for the base search's smaller bases]")
      ->check(CLI::Range(0.0, 100.0));
  sub->add_option("--creases", a->creases,
                  "DEG: crease patches, base edges whose faces bend by more than DEG degrees "
                  "bound the patches (predicted along the creases, never across), and the "
                  "remeshing keeps the input's creases on base edges; off: the roughness "
                  "segmentation; auto: 45 on piecewise smooth (CAD) meshes, whose creases form "
                  "long chains, off on others")
      ->capture_default_str()
      ->check(crease_angle_validator());
  sub->add_option("--remesh", a->remesh,
                  "auto: SR meshes of at least 3 levels as they are, others remeshed; always; "
                  "never (SR input only)")
      ->capture_default_str();
  sub->add_option("--base-search", a->base_search,
                  "under a byte budget or none (not --psnr), when the input is remeshed with the "
                  "automatic base size and levels: also remesh to a quarter and a half of that "
                  "base size at one level more (error bound 0.5 % unless --base-max-error is "
                  "given) and to twice it at its levels, code each SR mesh and keep the file "
                  "nearest the input (2-4x the remeshing time, each SR mesh coded and measured); "
                  "off: the automatic base only")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  add_read_flags(sub, a->read);
  sub->add_option("--threads", a->threads, "worker threads, 0 = all cores")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

Result<CodecInput> load_codec_input(const CodecArgs& a, bool searched) {
  auto border = parse_border_rule(a.border);
  if (!border) return border.error();
  auto policy = parse_remesh_policy(a.remesh);
  if (!policy) return policy.error();
  RemeshOptions remesh;
  remesh.levels = a.levels;
  remesh.base_vertices = a.base_vertices;
  // Not given: none for the codec's base (RemeshOptions: an explicit size), the remesher's default
  // for the base search's smaller ones (load_sr_input).
  remesh.base_max_error = a.base_max_error >= 0 ? a.base_max_error / 100 : -1;
  auto creases = parse_crease_angle(a.creases);
  if (!creases) return creases.error();
  remesh.crease_angle_degrees = *creases;
  remesh.evaluate = false;
  remesh.threads = a.threads;
  auto in = load_sr_input(a.input, remesh, *policy, a.read, searched && a.base_search == "on");
  if (!in) return in.error();
  CodecInput out{std::move(in.value()), {}};
  EncodeOptions& o = out.encode;
  o.border = *border;
  o.segment.clusters = a.clusters;
  o.segment.level = a.segment_level;
  // Remeshed with the automatic choice: the patches follow what the remeshing decided (its rule
  // sees the input; the encoder's alone would judge the SR mesh).
  o.crease_angle_degrees = *creases < 0 && out.sr.remeshed ? out.sr.crease_angle_degrees : *creases;
  o.quantization_bits = a.quantization_bits;
  o.base_position_bits = a.base_bits;
  o.base_normal_bits = a.base_normal_bits;
  o.tangent_weight = a.tangent_weight;
  o.transform = a.no_update || a.transform == "butterfly" ? WaveletTransform::kButterfly
                : a.transform == "auto"                   ? WaveletTransform::kAuto
                                                          : WaveletTransform::kLifted;
  o.threads = a.threads;
  o.reference_vertex_count = static_cast<uint32_t>(out.sr.original.vertex_count());
  return out;
}

Result<BestEncoding> encode_best(const SrInput& in, EncodeOptions o, const DistanceOptions& metric,
                                 const SurfaceIndex* input_index) {
  BestEncoding best;
  const size_t count = o.target_psnr > 0 ? 1 : in.sr_meshes.size();
  const bool measure = count > 1;
  std::optional<SurfaceIndex> own_index;
  if (measure) {
    o.reconstruct = true;  // what is measured
    if (!input_index) {
      auto built = SurfaceIndex::build(in.original, "input");
      if (!built) return built.error();
      own_index.emplace(std::move(built.value()));
      input_index = &*own_index;
    }
  }
  std::optional<Error> over_budget;  // of the smallest base whose fixed part is over the budget
  uint32_t over_budget_base = UINT32_MAX;
  bool chosen = false;
  double best_psnr = -INFINITY;
  for (size_t i = 0; i < count; ++i) {
    const SrMesh& sr = in.sr_meshes[i];
    BestEncoding::Trial trial;
    trial.base_vertices = sr.hierarchy.base_vertex_count();
    trial.levels = sr.hierarchy.levels();
    trial.sr_vertices = sr.hierarchy.total_vertex_count();
    auto encoded = encode_mesh(sr.hierarchy, sr.positions, o);
    if (!encoded) {
      // A budget below this SR mesh's fixed part (another one may fit), or an alternative the
      // encoder refuses: the others still count. The codec's own SR mesh must code.
      const bool budget = encoded.error().code == ErrorCode::kBudgetTooSmall;
      if (!measure || (i == 0 && !budget)) return encoded.error();
      if (budget && trial.base_vertices < over_budget_base) {
        over_budget = encoded.error();
        over_budget_base = trial.base_vertices;
      }
      trial.refused = encoded.error().message;
      best.trials.push_back(std::move(trial));
      continue;
    }
    trial.bytes = encoded->file.size();
    double psnr = -INFINITY;  // unmeasured (it cannot happen to a mesh the encoder accepted):
    if (measure) {            // kept only if nothing else is
      auto d = surface_distance(in.original, *input_index,
                                finest_mesh(encoded->hierarchy, encoded->reconstruction), metric);
      if (d)
        psnr = trial.psnr_input_db = d->psnr_db;
      else
        trial.unmeasured = d.error().message;
    }
    best.trials.push_back(std::move(trial));
    if (!chosen || psnr > best_psnr) {
      chosen = true;
      best_psnr = psnr;
      best.encoded = std::move(encoded.value());
      best.chosen = i;
    }
  }
  // Every SR mesh over the budget: the smallest fixed part is the one to beat.
  if (!chosen) return *over_budget;
  return best;
}

DistanceOptions base_search_metric(int threads) {
  DistanceOptions metric;
  metric.samples = kMinDefaultSamples;
  metric.threads = threads;
  metric.sample_vertices = false;  // the maximum is not used
  return metric;
}

nlohmann::json trials_json(const BestEncoding& best) {
  nlohmann::json trials = nlohmann::json::array();
  for (size_t i = 0; i < best.trials.size(); ++i) {
    const BestEncoding::Trial& t = best.trials[i];
    nlohmann::json j = {{"base_vertices", t.base_vertices},
                        {"levels", t.levels},
                        {"bytes", t.bytes ? nlohmann::json(t.bytes) : nlohmann::json(nullptr)},
                        {"psnr_input_db", finite_or_null(t.psnr_input_db)},
                        {"chosen", i == best.chosen}};
    j["sr_vertices"] = t.sr_vertices;
    if (!t.refused.empty()) j["refused"] = t.refused;
    if (!t.unmeasured.empty()) j["unmeasured"] = t.unmeasured;
    trials.push_back(std::move(j));
  }
  return trials;
}

nlohmann::json finite_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

const char* transform_name(bool lifted) {
  return lifted ? "lifted butterfly" : "butterfly";
}

std::string stream_name(uint32_t stream) {
  if (stream == kGlobalStream) return "global";
  if (stream == kBorderStream) return "border";
  return fmt::format("patch {}", stream);
}

nlohmann::json stream_json(const StreamSummary& s) {
  nlohmann::json j = {{"stream", stream_name(s.stream)},
                      {"entries", s.entries},
                      {"coded_bytes", s.coded_bytes},
                      {"initial_distortion", s.initial_distortion},
                      {"distortion", s.distortion}};
  if (s.stream < kBorderStream) j["patch"] = s.stream;
  if (s.cluster >= 0) j["cluster"] = s.cluster;
  if (s.full_bytes && !s.stopped_early) j["full_bytes"] = s.full_bytes;
  return j;
}

nlohmann::json encoded_json(const EncodedMesh& e) {
  nlohmann::json streams = nlohmann::json::array();
  for (const StreamSummary& s : e.streams) streams.push_back(stream_json(s));
  return {{"bytes", e.file.size()},
          {"levels", e.hierarchy.levels()},
          {"base_vertices", e.hierarchy.base_vertex_count()},
          {"sr_vertices", e.hierarchy.total_vertex_count()},
          {"patches", e.patch_count},
          {"segmentation_level", e.segmentation_level},
          {"step", e.step},
          {"level_weights", e.level_weights},
          {"tangent_weight", e.tangent_weight},
          {"crease_angle_degrees", e.crease_angle_degrees},
          {"base_position_bits", e.base_position_bits},
          {"base_normal_bits", e.base_normal_bits},
          {"transform", transform_name(e.lifted)},
          {"layers", e.layers},
          {"estimated_distortion", e.estimated_distortion},
          {"parts",
           {{"header", e.header_bytes},
            {"base_mesh", e.base_bytes},
            {"segmentation", e.segmentation_bytes},
            {"coefficients", e.coefficient_bytes},
            {"container", e.container_bytes}}},
          {"streams", streams},
          {"seconds",
           {{"base", e.seconds.base},
            {"segment", e.seconds.segment},
            {"analyze", e.seconds.analyze},
            {"entropy", e.seconds.entropy},
            {"allocate", e.seconds.allocate},
            {"encode_total", e.seconds.total}}}};
}

Result<Ok> parse_patch_budgets(const std::string& spec, DecodeOptions& options) {
  auto bad = [&](const std::string& item) {
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("--patches: expected ID:BYTES items (BYTES a number or 'all', "
                                  "ID a patch number or '*'), got '{}'",
                                  item));
  };
  std::stringstream in(spec);
  std::string item;
  while (std::getline(in, item, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == item.size()) return bad(item);
    const std::string id = item.substr(0, colon), value = item.substr(colon + 1);
    uint64_t bytes = UINT64_MAX;
    if (value != "all") {
      size_t used = 0;
      try {
        bytes = std::stoull(value, &used);
      } catch (...) {
        return bad(item);
      }
      if (used != value.size()) return bad(item);
    }
    if (id == "*") {
      options.default_patch_bytes = bytes;
      continue;
    }
    size_t used = 0;
    unsigned long patch = 0;
    try {
      patch = std::stoul(id, &used);
    } catch (...) {
      return bad(item);
    }
    if (used != id.size() || patch >= (1ul << 31)) return bad(item);
    options.patch_bytes.push_back({static_cast<uint32_t>(patch), bytes});
  }
  return Ok{};
}

}  // namespace srwave::cli
