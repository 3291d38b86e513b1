// The mesh encoder: SR mesh -> .srw (include/srwave/mesh_codec.h, docs/codec.md).
#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "codec/base_mesh_coder.h"
#include "codec/base_precision.h"
#include "codec/bitplane_coder.h"
#include "codec/codec_payloads.h"
#include "codec/patch_streams.h"
#include "codec/rate_allocation.h"
#include "hierarchy/fresh_array.h"
#include "patch/patch_transform.h"
#include "srwave/container.h"
#include "srwave/format.h"
#include "srwave/mesh_codec.h"

namespace srwave {
namespace {

using namespace codec;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr uint64_t kContainerFixed = format::kContainerHeaderBytes + 4;  // header + index CRC
// Automatic base precision: the first encoding uses a guess, then the Lagrangian choice among
// the candidates (base_precision.h) may ask for one more encoding of the coefficients.
constexpr int kGuessBudgeted = 14, kGuessFull = 16;
constexpr int kBaseRounds = 3;

// The first guess of the automatic base precision under a byte budget (a wrong guess costs a
// second encoding). What the choice picked at 0.25, 0.5, 1, 2, 3, 4 and 6 bits per SR vertex: on
// fandisk (100 base vertices, 4 levels) 8, 10, 12, 14, 16, 16, 16; on lion-head (520, 4) 11, 12,
// 16, 16, 16, 16, 14. Low rates keep 14: their choice also depends on the first coding (a guess
// of 8 made lion-head's 2-bpv file 3 dB worse).
int guess_base_bits(uint64_t budget, uint64_t sr_vertices) {
  const double per_vertex = 8.0 * double(budget) / double(std::max<uint64_t>(sr_vertices, 1));
  return per_vertex >= 3 ? 16 : kGuessBudgeted;
}

constexpr uint64_t kChunkIndex = 10;  // a typical index entry (the fit loop corrects it)

struct CodedStream {
  const StreamLayout* layout = nullptr;
  EncodedCoefficients encoded;
  RdCurve curve;
  bool all_planes = false;  // coded to its last plane (not stopped early for a budget)
};

// Estimated distortion of a stream cut after `bytes`: linear between the curve's points (a cut
// inside a pass decodes the part of the pass it holds).
double distortion_at(const RdCurve& c, uint64_t bytes) {
  size_t i = 0;
  while (i + 1 < c.bytes.size() && c.bytes[i + 1] <= bytes) ++i;
  if (i + 1 == c.bytes.size() || c.bytes[i] == bytes) return c.distortion[i];
  const double t = double(bytes - c.bytes[i]) / double(c.bytes[i + 1] - c.bytes[i]);
  return c.distortion[i] + t * (c.distortion[i + 1] - c.distortion[i]);
}

Status validate(const SrHierarchy& h, std::span<const Vec3d> positions, const EncodeOptions& o) {
  if (h.levels() < 1)
    return make_error(ErrorCode::kNotSemiRegular, "the mesh has no subdivision level to code");
  if (positions.size() != h.total_vertex_count())
    return make_error(ErrorCode::kInvalidArgument, "position count differs from the hierarchy");
  for (const Vec3d& p : positions)
    if (!is_finite(p)) return make_error(ErrorCode::kInvalidMesh, "non-finite vertex position");
  if (o.quantization_bits < 4 || o.quantization_bits > 24)
    return make_error(ErrorCode::kInvalidArgument, "quantisation bits must be in [4, 24]");
  if (o.base_position_bits != 0 && (o.base_position_bits < 4 || o.base_position_bits > 24))
    return make_error(ErrorCode::kInvalidArgument, "base position bits must be 0 or in [4, 24]");
  if (o.base_normal_bits < -1 || o.base_normal_bits > format::kMaxBaseNormalBits)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("base normal bits must be -1 (automatic) or in [0, {}]",
                                  format::kMaxBaseNormalBits));
  if (o.max_bytes && o.target_psnr > 0)
    return make_error(ErrorCode::kInvalidArgument, "give a byte budget or a PSNR target, not both");
  if (o.target_psnr < 0 || !std::isfinite(o.target_psnr))
    return make_error(ErrorCode::kInvalidArgument, "the PSNR target must be positive");
  if (!(o.min_patch_share >= 0 && o.min_patch_share <= 1))
    return make_error(ErrorCode::kInvalidArgument, "the minimum patch share must be in [0, 1]");
  if (!(o.tangent_weight >= format::kMinTangentWeight && o.tangent_weight <= 1))
    return make_error(ErrorCode::kInvalidArgument, "the tangent weight must be in [1/1024, 1]");
  if (o.layers < 0 || o.layers > 64)
    return make_error(ErrorCode::kInvalidArgument, "layers must be in [0, 64]");
  return Ok{};
}

double psnr_of(std::span<const Vec3d> a, std::span<const Vec3d> b, double diagonal) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += squared_norm(a[i] - b[i]);
  const double rms = std::sqrt(sum / double(std::max<size_t>(a.size(), 1)));
  return rms > 0 ? 20 * std::log10(diagonal / rms) : INFINITY;
}

class Encoder {
 public:
  Encoder(const SrHierarchy& h, std::span<const Vec3d> positions, const EncodeOptions& o)
      : input_h_(h), input_positions_(positions), o_(o) {}

  Result<EncodedMesh> run();

 private:
  Status prepare_base(BasePrecision precision);
  Status prepare_patches();
  void prepare_coefficients();
  void closed_loop();
  Status entropy_code(uint64_t max_bytes);
  void write_fixed_chunks();
  Status encode_coefficient_streams(BasePrecision precision, uint64_t max_bytes);
  uint64_t fixed_bytes() const;
  // `weighed`: whether the allocation took a segment (a slope to weigh the base error by).
  BasePrecision choose_base(uint64_t budget, bool* weighed);
  Result<uint64_t> psnr_budget(EncodedMesh* out);
  Result<std::string> assemble(uint64_t budget, EncodedMesh* out, bool reconstruct = true);
  std::vector<Vec3d> reconstruct_cut(const std::vector<uint64_t>& keep);

  // The positions the base is coded from: the input's, or with the lifted transform (once
  // prepare_patches has made them) the input's with its base vertices at their coarse values.
  std::span<const Vec3d> base_source() const {
    return lifted_ && !lifted_input_.empty() ? std::span<const Vec3d>(lifted_input_)
                                             : input_positions_;
  }

  const SrHierarchy& input_h_;
  std::span<const Vec3d> input_positions_;
  const EncodeOptions& o_;
  // The lifted transform (format version 8: with several streams each odd vertex updates only
  // the ends of its edge in its own stream).
  bool lifted_ = o_.transform == WaveletTransform::kLifted;
  // The lifting of this file's transform: the update with the lifted Butterfly, restricted to
  // each stream when there are several (prepare_patches made them).
  LiftingOptions lifting() const {
    LiftingOptions l{.threads = o_.threads, .update = lifted_};
    if (lifted_ && layouts_.size() > 1) l.update_streams = transform_.vertex_stream;
    return l;
  }
  std::vector<Vec3d> lifted_input_;  // base_source() of the lifted transform

  EncodedBase base_;
  std::vector<uint8_t> chosen_base_bytes_;  // Draco's coding at the chosen bits, if made there
  Segmentation segmentation_;
  PatchTransform transform_;
  std::vector<Vec3d> target_;  // SR input in decoder order (exact base)
  std::vector<Vec3d> detail_;  // analysis output (global frame)
  // detail_ holds the lifted analysis of target_ with transform_ (prepare_patches made it for
  // the base): prepare_coefficients need not make it again.
  bool detail_is_lifted_analysis_ = false;
  // Weighted local coefficients in stream order (the streams' entries one after the other), so
  // each stream codes a slice; slot_[v - first odd] is vertex v's entry.
  std::vector<Vec3d> local_;
  std::vector<uint32_t> slot_;
  std::vector<size_t> stream_offset_;
  std::vector<uint32_t> magnitudes_;    // the stream encoders' quantised magnitudes, same order
  std::vector<Vec3d> positions_;        // scratch: the closed loop's and a cut's reconstruction
  bool closed_loop_positions_ = false;  // positions_ holds the closed loop's reconstruction
  std::vector<double> weights_;
  std::vector<Vec3d> component_weights_;  // per level: weights_ times (1, τ, τ)
  // τ as the file stores it (f32): the encoder uses that value, as the decoder will.
  double tangent_weight_ = static_cast<float>(o_.tangent_weight);
  double step_ = 0, diagonal_ = 0;
  std::vector<StreamLayout> layouts_;
  std::vector<CodedStream> streams_;
  std::vector<uint8_t> header_, segmentation_bytes_;
  EncodedMesh::Seconds seconds_;
};

// Codes the base mesh; a new base that Draco orders like the previous one keeps the hierarchy
// and everything built on it (only the coefficients depend on the quantised positions).
Status Encoder::prepare_base(BasePrecision precision) {
  auto t = Clock::now();
  auto base =
      encode_base_mesh(input_h_, base_source(), precision.position_bits, precision.normal_bits,
                       target_.empty() ? nullptr : &base_, std::move(chosen_base_bytes_));
  chosen_base_bytes_.clear();
  if (!base) return base.error();
  const bool same_order = base->kept_previous;
  base_ = std::move(base.value());
  if (!same_order) {
    const SrHierarchy& h = base_.hierarchy;
    srwave::detail::renew_fresh(target_, h.total_vertex_count());
    target_.resize(h.total_vertex_count());
    for (uint32_t v = 0; v < target_.size(); ++v)
      target_[v] = input_positions_[base_.source_vertex[v]];
    diagonal_ = bounding_box(target_).diagonal();
    if (!(diagonal_ > 0)) return make_error(ErrorCode::kInvalidMesh, "the mesh has no extent");
    layouts_.clear();  // prepare_patches again
  }
  seconds_.base += seconds_since(t);
  return Ok{};
}

Status Encoder::prepare_patches() {
  const SrHierarchy& h = base_.hierarchy;
  const int levels = h.levels();
  auto t = Clock::now();
  std::vector<Vec3d>& global_detail = detail_;  // reused by prepare_coefficients
  detail_is_lifted_analysis_ = false;
  srwave::detail::renew_fresh(global_detail, target_.size());
  global_detail.assign(target_.begin(), target_.end());
  std::copy(base_.base_positions.begin(), base_.base_positions.end(), global_detail.begin());
  Stencils global = build_stencils(h, Predictor::kButterfly);
  analyze(h, global, global_detail, {.threads = o_.threads});
  SegmentOptions so = o_.segment;
  if (so.level < 0) so.level = std::max(levels - 3, 0);
  if (so.level >= levels)
    return make_error(
        ErrorCode::kInvalidArgument,
        fmt::format("segmentation level {} needs more than {} levels", so.level, levels));
  if (o_.min_patch_share > 0)
    so.min_patch_faces = std::max(so.min_patch_faces,
                                  static_cast<size_t>(o_.min_patch_share * h.face_count[so.level]));
  auto seg = segment(h, global_detail, so);
  if (!seg) return seg.error();
  segmentation_ = std::move(seg.value());
  // One patch (one cluster, or small patches merged): the same said at level 0 codes one stream
  // instead of a global one for levels 1..c and the patch's, and spares a stream header, its
  // chunks and the split of the allocation (docs/codec.md, step 3).
  if (o_.segment.level < 0 && segmentation_.patch_count() == 1 && segmentation_.level > 0) {
    segmentation_.level = 0;
    segmentation_.face_patch.assign(h.base_triangles.size(), 0);
    segmentation_.vertex_roughness.clear();
    segmentation_.vertex_cluster.clear();
  }
  if (segmentation_.patch_count() > kMaxPatches)
    return make_error(ErrorCode::kLimit, fmt::format("{} patches exceed the limit of {}",
                                                     segmentation_.patch_count(), kMaxPatches));
  // One patch: the global table is the transform's. Else the transform's table, about as large
  // as the global one, takes over its memory.
  auto transform =
      segmentation_.patch_count() == 1
          ? single_patch_transform(h, segmentation_.level, o_.border, std::move(global))
          : build_patch_transform(h, segmentation_.level, segmentation_.face_patch, o_.border,
                                  std::move(global));
  if (!transform) return transform.error();
  transform_ = std::move(transform.value());
  layouts_ = stream_layouts(h, transform_);
  const uint32_t first = h.vertex_count[0];
  srwave::detail::renew_fresh(slot_, h.total_vertex_count() - first);
  slot_.resize(h.total_vertex_count() - first);
  stream_offset_.assign(1, 0);
  for (const StreamLayout& layout : layouts_) {
    const size_t offset = stream_offset_.back();
    for (size_t k = 0; k < layout.vertices.size(); ++k)
      slot_[layout.vertices[k] - first] = static_cast<uint32_t>(offset + k);
    stream_offset_.push_back(offset + layout.vertices.size());
  }
  if (lifted_) {
    // The lifted analysis' coarse level, what the base is then coded from (the input's vertex
    // ids). The segmentation is done with: its memory serves.
    global_detail.assign(target_.begin(), target_.end());
    analyze(h, transform_.stencils, global_detail, lifting());
    lifted_input_.assign(input_positions_.begin(), input_positions_.end());
    for (uint32_t v = 0; v < h.vertex_count[0]; ++v)
      lifted_input_[base_.source_vertex[v]] = global_detail[v];
    detail_is_lifted_analysis_ = true;
  }
  seconds_.segment += seconds_since(t);
  return Ok{};
}

// The coefficients are computed against the quantised base: the base error stays on the base
// vertices instead of spreading through every level.
void Encoder::prepare_coefficients() {
  const SrHierarchy& h = base_.hierarchy;
  const int levels = h.levels();
  const auto t = Clock::now();
  // With the update step every level's even vertices are averages: the base error cannot stay
  // on the base vertices, and the analysis starts from the input as it is (the one the base
  // was coded from, when prepare_patches' is still there).
  if (!(lifted_ && detail_is_lifted_analysis_)) {
    srwave::detail::renew_fresh(detail_, target_.size());
    detail_.assign(target_.begin(), target_.end());
    if (!lifted_)
      std::copy(base_.base_positions.begin(), base_.base_positions.end(), detail_.begin());
    analyze(h, transform_.stencils, detail_, lifting());
    detail_is_lifted_analysis_ = lifted_;
  }
  weights_.clear();
  for (int j = 1; j <= levels; ++j) {
    const double gain =
        lifted_ ? lifted_synthesis_gain(levels - j) : butterfly_synthesis_gain(levels - j);
    weights_.push_back(static_cast<float>(std::sqrt(gain)));
  }
  component_weights_ = component_weights(weights_, tangent_weight_);
  step_ = diagonal_ / std::ldexp(1.0, o_.quantization_bits);
  closed_loop();
  seconds_.analyze += seconds_since(t);
}

// Frames from the full-rate reconstruction, level by level: what the decoder of the whole
// stream computes, so at full rate both sides use the same frames exactly.
void Encoder::closed_loop() {
  const SrHierarchy& h = base_.hierarchy;
  const uint32_t first = h.vertex_count[0];
  srwave::detail::renew_fresh(local_, slot_.size());
  local_.resize(slot_.size());
  srwave::detail::renew_fresh(positions_, h.total_vertex_count());
  positions_.resize(h.total_vertex_count());
  std::copy(base_.base_positions.begin(), base_.base_positions.end(), positions_.begin());
  CodecFrames frames(h, transform_);
  const double q = step_;
  const std::vector<Vec3d> inverse_weights = inverse_component_weights(component_weights_);
  reconstruct_levels(
      h, transform_.stencils, frames, positions_,
      [&](int j, uint32_t v, const LocalFrame& f) {
        const Vec3d w = component_weights_[j - 1], inverse = inverse_weights[j - 1];
        const Vec3d d = to_local(f, detail_[v]);
        const Vec3d l{d.x * w.x, d.y * w.y, d.z * w.z};
        local_[slot_[v - first]] = l;
        Vec3d deq;
        for (int c = 0; c < 3; ++c) {
          // The decoder's reconstruction of a fully decoded component
          // (bitplane_coder).
          const int32_t m = static_cast<int32_t>(std::floor(std::abs(l[c]) / q));
          const double r = codec::reconstruct(m, 0, 0.0) * q;
          deq[c] = m == 0 ? 0.0 : (l[c] < 0 ? -r : r);
        }
        return from_local(f, {deq.x * inverse.x, deq.y * inverse.y, deq.z * inverse.z});
      },
      lifting());
  closed_loop_positions_ = true;
}

// The RD curve of a stream coded so far (truncation point bytes are bounds until it is
// finished, `total` its length).
RdCurve curve_of_points(const EncodedCoefficients& e, uint64_t total) {
  RdCurve c;
  c.bytes.push_back(0);
  c.distortion.push_back(e.initial_distortion);
  for (const TruncationPoint& t : e.truncation_points) {
    c.bytes.push_back(std::max(c.bytes.back(), std::min<uint64_t>(t.bytes, total)));
    c.distortion.push_back(t.distortion);
  }
  if (c.bytes.back() != total) {  // the whole stream is always a cut
    c.bytes.push_back(total);
    c.distortion.push_back(c.distortion.back());
  }
  return c;
}

// Codes the streams plane by plane, all together, and stops (under a budget) once the budget's
// allocation ends at least one whole plane before the end of every stream still open: the
// passes after that cannot be taken (the weights make a plane's passes worth about the same per
// byte in every stream, and later passes of a stream are worth less than earlier ones).
Status Encoder::entropy_code(uint64_t max_bytes) {
  auto t = Clock::now();
  const size_t n = layouts_.size();
  std::vector<StreamEncoder> coders(n);
  std::vector<std::optional<Error>> errors(n);
  // The streams' quantised magnitudes in one array: one set of (huge) page faults.
  srwave::detail::renew_fresh(magnitudes_, 3 * local_.size());
  magnitudes_.resize(3 * local_.size());
  tbb::parallel_for(size_t{0}, n, [&](size_t s) {
    const size_t entries = layouts_[s].vertices.size();
    const std::span<const Vec3d> coefficients(local_.data() + stream_offset_[s], entries);
    const std::span<uint32_t> magnitudes(magnitudes_.data() + 3 * stream_offset_[s], 3 * entries);
    const Status started = coders[s].start(layouts_[s].tree, coefficients, {step_, 0.0}, magnitudes,
                                           &layouts_[s].layout);
    if (!started) errors[s] = started.error();
  });
  for (auto& e : errors)
    if (e)
      return make_error(e->code, e->code == ErrorCode::kLimit
                                     ? e->message + " (lower --quantization-bits)"
                                     : e->message);
  // planes[s]: planes to code for stream s in this round.
  auto code = [&](const std::vector<int>& planes) {
    tbb::parallel_for(size_t{0}, n, [&](size_t s) {
      for (int k = 0; k < planes[s] && coders[s].next_plane() >= 0; ++k) coders[s].code_plane();
    });
  };
  std::vector<int> planes(n, 0);
  if (max_bytes == UINT64_MAX) {
    planes.assign(n, 64);
    code(planes);
  } else {
    int top = -1;
    for (const StreamEncoder& c : coders) top = std::max(top, c.next_plane());
    for (int p = top; p >= 0; --p) {
      uint64_t total = 0;
      for (size_t s = 0; s < n; ++s) {
        planes[s] = coders[s].next_plane() == p;
        total += coders[s].bytes_bound();
      }
      if (total >= max_bytes) break;
      code(planes);
    }
    const uint64_t fixed = fixed_bytes() + n * (kChunkIndex + 2);
    const uint64_t budget = max_bytes > fixed ? max_bytes - fixed : 0;
    for (;;) {
      std::vector<RdCurve> curves(n);
      for (size_t s = 0; s < n; ++s)
        curves[s] = curve_of_points(coders[s].coded(), coders[s].bytes_bound());
      const Allocation a = allocate(curves, budget);
      bool more = false;
      for (uint32_t s = 0; s < n; ++s) {
        // The bytes at the end of the last plane but one (2 truncation points a plane).
        const auto& points = coders[s].coded().truncation_points;
        const uint64_t margin = points.size() >= 3 ? points[points.size() - 3].bytes : 0;
        planes[s] = coders[s].next_plane() >= 0 && a.stream_bytes(curves, s) > margin;
        more = more || planes[s];
      }
      if (!more) break;
      code(planes);
    }
  }
  streams_.assign(n, {});
  tbb::parallel_for(size_t{0}, n, [&](size_t s) {
    streams_[s].layout = &layouts_[s];
    streams_[s].all_planes = coders[s].next_plane() < 0;
    streams_[s].encoded = coders[s].finish();
    streams_[s].curve = curve_of_points(streams_[s].encoded, streams_[s].encoded.bytes.size());
  });
  seconds_.entropy += seconds_since(t);
  return Ok{};
}

std::vector<Vec3d> Encoder::reconstruct_cut(const std::vector<uint64_t>& keep) {
  // Every stream whole: the decoder's reconstruction is the closed loop's (same coefficients,
  // frames and synthesis), still in positions_ unless an earlier cut took it.
  bool whole = closed_loop_positions_;
  for (size_t s = 0; s < streams_.size(); ++s)
    whole = whole && streams_[s].all_planes && keep[s] == streams_[s].encoded.bytes.size();
  if (whole) {
    closed_loop_positions_ = false;
    return std::move(positions_);
  }
  std::vector<std::span<const uint8_t>> bytes(streams_.size());
  for (size_t s = 0; s < streams_.size(); ++s)
    bytes[s] = std::span<const uint8_t>(streams_[s].encoded.bytes).first(keep[s]);
  // The analysis output is not needed any more: its memory holds the decoded coefficients.
  std::vector<Vec3d>& local = detail_;
  detail_is_lifted_analysis_ = false;
  local.assign(base_.hierarchy.total_vertex_count(), Vec3d{0, 0, 0});
  // Streams written by this encoder always decode.
  (void)decode_streams(layouts_, bytes, {step_, 0.0}, local);
  // The closed loop's scratch is not needed any more: its memory holds the reconstruction.
  closed_loop_positions_ = false;
  return reconstruct_positions(base_.hierarchy, transform_, transform_.stencils,
                               base_.base_positions, local, component_weights_, lifting(),
                               std::move(positions_));
}

uint64_t Encoder::fixed_bytes() const {
  return kContainerFixed + 3 * kChunkIndex + header_.size() + base_.bytes.size() +
         segmentation_bytes_.size() + (o_.rd_table ? kChunkIndex + 2 * layouts_.size() : 0);
}

// Cuts the streams for `budget` bytes of file (UINT64_MAX: all), lays them out in layers and
// writes the container. Fills `out`'s figures when given, and its reconstruction if asked (the
// file is the same either way).
Result<std::string> Encoder::assemble(uint64_t budget, EncodedMesh* out, bool reconstruct) {
  const bool table = o_.rd_table;
  const uint64_t fixed = fixed_bytes();
  const uint64_t per_part = kChunkIndex + (table ? 2 : 0);
  if (budget != UINT64_MAX && budget < fixed + per_part)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("a budget of {} bytes is below the {} bytes of the header, base "
                                  "mesh and segmentation",
                                  budget, fixed + per_part));
  std::vector<RdCurve> curves;
  for (const CodedStream& s : streams_) curves.push_back(s.curve);
  uint64_t parts_estimate = streams_.size();
  for (int attempt = 0;; ++attempt) {
    const uint64_t overhead = fixed + parts_estimate * per_part;
    const uint64_t coefficient_budget =
        budget == UINT64_MAX ? UINT64_MAX : (budget > overhead ? budget - overhead : 0);
    const Allocation allocation = allocate(curves, coefficient_budget);
    size_t nonempty = 0;
    for (size_t s = 0; s < streams_.size(); ++s) nonempty += allocation.cut[s] > 0;
    int layers = o_.layers;
    if (layers == 0)
      layers = static_cast<int>(
          std::clamp<uint64_t>(allocation.bytes / (256 * std::max<uint64_t>(nonempty, 1)), 1, 12));
    const auto cuts = quality_layers(curves, allocation, layers);
    std::vector<double> final_distortion(streams_.size());
    for (uint32_t s = 0; s < streams_.size(); ++s)
      final_distortion[s] = distortion_at(curves[s], allocation.stream_bytes(curves, s));

    std::vector<Chunk> chunks;
    chunks.push_back({ChunkType::kHeader, 0, 0, header_});
    chunks.push_back({ChunkType::kBaseMesh, 0, 0, base_.bytes});
    chunks.push_back({ChunkType::kSegmentation, 0, 0, segmentation_bytes_});
    DistortionTable distortion;
    for (const CodedStream& s : streams_)
      distortion.stream_initial.push_back(s.encoded.initial_distortion);
    std::vector<uint64_t> previous(streams_.size(), 0);
    for (int l = 0; l < layers; ++l)
      for (size_t s = 0; s < streams_.size(); ++s) {
        const uint64_t from = previous[s], to = cuts[l][s];
        if (to <= from) continue;
        const auto& bytes = streams_[s].encoded.bytes;
        chunks.push_back({ChunkType::kCoefficients, static_cast<uint16_t>(l),
                          streams_[s].layout->id,
                          std::vector<uint8_t>(bytes.begin() + from, bytes.begin() + to)});
        distortion.after_part.push_back(l + 1 == layers ? final_distortion[s]
                                                        : distortion_at(curves[s], to));
        previous[s] = cuts[l][s];
      }
    const uint64_t parts = chunks.size() - 3;
    if (table)
      chunks.push_back({ChunkType::kRateDistortion, 0, 0, write_distortion_table(distortion)});
    auto file = write_container(chunks);
    if (!file) return file.error();
    const bool fits = budget == UINT64_MAX || file->size() <= budget;
    if (!fits && attempt < 8) {
      parts_estimate = std::max(parts_estimate, parts) + (attempt > 0 ? 2 : 0);
      continue;
    }
    if (!fits)
      return make_error(ErrorCode::kInvalidArgument,
                        fmt::format("cannot fit the file in {} bytes", budget));
    if (out) {
      out->layers = layers;
      out->estimated_distortion = allocation.distortion;
      out->coefficient_bytes = allocation.bytes;
      out->header_bytes = header_.size();
      out->base_bytes = base_.bytes.size();
      out->segmentation_bytes = segmentation_bytes_.size();
      out->container_bytes = file->size() - allocation.bytes - header_.size() - base_.bytes.size() -
                             segmentation_bytes_.size();
      out->streams.clear();
      for (size_t s = 0; s < streams_.size(); ++s) {
        const uint32_t id = streams_[s].layout->id;
        StreamSummary sum;
        sum.stream = id;
        sum.entries = static_cast<uint32_t>(layouts_[s].vertices.size());
        sum.cluster = id < segmentation_.patch_count() ? segmentation_.patch_cluster[id] : -1;
        sum.coded_bytes = allocation.stream_bytes(curves, static_cast<uint32_t>(s));
        sum.full_bytes = streams_[s].encoded.bytes.size();
        sum.initial_distortion = streams_[s].encoded.initial_distortion;
        sum.distortion = final_distortion[s];
        out->streams.push_back(sum);
      }
      if (reconstruct) {
        std::vector<uint64_t> keep(streams_.size());
        for (uint32_t s = 0; s < streams_.size(); ++s) keep[s] = allocation.stream_bytes(curves, s);
        out->reconstruction = reconstruct_cut(keep);
      } else {
        out->reconstruction = {};  // not one a PSNR search left
      }
    }
    return file;
  }
}

BasePrecision Encoder::choose_base(uint64_t budget, bool* weighed) {
  std::vector<RdCurve> curves;
  for (const CodedStream& s : streams_) curves.push_back(s.curve);
  const uint64_t fixed = fixed_bytes() + streams_.size() * (kChunkIndex + 2);
  const uint64_t coefficients =
      budget == UINT64_MAX ? UINT64_MAX : (budget > fixed ? budget - fixed : 0);
  std::vector<int> position_bits, normal_bits;
  if (o_.base_position_bits != 0) position_bits.push_back(o_.base_position_bits);
  if (o_.base_normal_bits >= 0) {
    normal_bits.push_back(o_.base_normal_bits);
  } else {
    normal_bits.push_back(0);
    if (const int k = balanced_normal_bits(tangent_weight_); k > 0) normal_bits.push_back(k);
  }
  const Allocation a = allocate(curves, coefficients);
  *weighed = !a.taken.empty();
  const int64_t room =
      budget == UINT64_MAX ? kNoCoefficientBudget : int64_t(budget) - int64_t(fixed);
  return choose_base_precision(input_h_, base_source(), curves, a, room, base_, tangent_weight_,
                               lifted_, position_bits, normal_bits, &chosen_base_bytes_);
}

void Encoder::write_fixed_chunks() {
  const SrHierarchy& h = base_.hierarchy;
  CodecHeader header;
  header.levels = h.levels();
  header.border = o_.border;
  header.segmentation_level = segmentation_.level;
  header.base_position_bits = base_.position_bits;
  header.base_normal_bits = base_.normal_bits;
  header.base_normal_step = base_.normal_step;
  header.step = step_;
  header.rounding = 0;
  header.base_vertices = h.base_vertex_count();
  header.base_faces = static_cast<uint32_t>(h.base_triangles.size());
  header.reference_vertex_count =
      o_.reference_vertex_count ? o_.reference_vertex_count : h.total_vertex_count();
  for (double w : weights_) header.level_weights.push_back(static_cast<float>(w));
  header.tangent_weight = static_cast<float>(tangent_weight_);
  header.lifted = lifted_;
  header_ = write_codec_header(header);
  segmentation_bytes_ = write_segmentation({segmentation_.patch_count(), segmentation_.clusters,
                                            segmentation_.patch_cluster, segmentation_.face_patch},
                                           header.base_faces);
}

// Everything that depends on the quantised base: coefficients, streams, fixed chunks.
Status Encoder::encode_coefficient_streams(BasePrecision precision, uint64_t max_bytes) {
  SRWAVE_TRY(prepare_base(precision));
  if (layouts_.empty()) {
    // With the lifted transform the first base is the input's: the coarse values it is coded
    // from come with the hierarchy (prepare_patches), and then the base is coded again.
    const bool first_lifted = lifted_ && lifted_input_.empty();
    SRWAVE_TRY(prepare_patches());
    if (first_lifted) SRWAVE_TRY(prepare_base(precision));
    if (layouts_.empty()) SRWAVE_TRY(prepare_patches());
  }
  prepare_coefficients();
  write_fixed_chunks();
  SRWAVE_TRY(entropy_code(max_bytes));
  return Ok{};
}

// Smallest budget whose reconstruction reaches the target PSNR: bisection on the measured PSNR,
// which grows with the budget up to the noise of single refinement bits.
Result<uint64_t> Encoder::psnr_budget(EncodedMesh* out) {
  auto full = assemble(UINT64_MAX, out);
  if (!full) return full.error();
  const double best = psnr_of(out->reconstruction, target_, diagonal_);
  if (best < o_.target_psnr)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("a PSNR of {:.2f} dB is above the {:.2f} dB the quantisation "
                                  "floor allows (raise --quantization-bits or --tangent-weight)",
                                  o_.target_psnr, best));
  uint64_t lo = 0, hi = full->size();
  while (hi - lo > std::max<uint64_t>(16, hi / 256)) {
    const uint64_t mid = lo + (hi - lo) / 2;
    auto trial = assemble(mid, out);
    if (trial && psnr_of(out->reconstruction, target_, diagonal_) >= o_.target_psnr)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

Result<EncodedMesh> Encoder::run() {
  const auto start = Clock::now();
  SRWAVE_TRY(validate(input_h_, input_positions_, o_));
  const bool automatic = o_.base_position_bits == 0 || o_.base_normal_bits < 0;
  // Streams past the file's budget are never used (a PSNR target needs them whole).
  const uint64_t stream_limit = o_.max_bytes ? o_.max_bytes : UINT64_MAX;
  BasePrecision guess;
  guess.position_bits = o_.base_position_bits != 0 ? o_.base_position_bits
                        : o_.max_bytes
                            ? guess_base_bits(o_.max_bytes, input_h_.total_vertex_count())
                        : o_.target_psnr > 0 ? kGuessBudgeted
                                             : kGuessFull;
  guess.normal_bits =
      o_.base_normal_bits >= 0 ? o_.base_normal_bits : balanced_normal_bits(tangent_weight_);
  SRWAVE_TRY(encode_coefficient_streams(guess, stream_limit));

  const auto t = Clock::now();
  EncodedMesh out;
  uint64_t budget = o_.max_bytes ? o_.max_bytes : UINT64_MAX;
  auto find_budget = [&]() -> Status {
    if (o_.target_psnr <= 0) return Ok{};
    auto b = psnr_budget(&out);
    if (!b) return b.error();
    budget = *b;
    return Ok{};
  };
  SRWAVE_TRY(find_budget());
  // The choice depends on the coding it starts from: when the guess left no coefficient bytes
  // (no slope to weigh the error by) it can only pick the smallest base, so it chooses once more
  // from that coding (at most kBaseRounds codings in all).
  for (int round = 1; automatic && round < kBaseRounds; ++round) {
    bool weighed = false;
    const BasePrecision chosen = choose_base(budget, &weighed);
    if (chosen.position_bits == base_.position_bits && chosen.normal_bits == base_.normal_bits)
      break;
    SRWAVE_TRY(encode_coefficient_streams(chosen, stream_limit));
    SRWAVE_TRY(find_budget());
    if (weighed) break;
  }
  auto file = assemble(budget, &out, o_.reconstruct);
  if (!file) return file.error();
  seconds_.allocate = seconds_since(t);
  out.file = std::move(file.value());
  out.hierarchy = std::move(base_.hierarchy);
  out.sr_positions = std::move(target_);
  out.input_vertex = std::move(base_.source_vertex);
  out.patch_count = segmentation_.patch_count();
  out.segmentation_level = segmentation_.level;
  out.step = step_;
  out.level_weights = weights_;
  out.tangent_weight = tangent_weight_;
  out.base_position_bits = base_.position_bits;
  out.base_normal_bits = base_.normal_bits;
  out.lifted = lifted_;
  seconds_.total = seconds_since(start);
  out.seconds = seconds_;
  return out;
}

// The error of a reconstruction against the caller's positions as the allocation weighs it:
// along the SR input's vertex normal in full, within the tangent plane times τ^2 (a tangential
// error barely moves the surface: EncodeOptions::tangent_weight).
double weighted_error(const EncodedMesh& e, std::span<const Vec3d> positions,
                      std::span<const Vec3d> normals) {
  const double tau2 = e.tangent_weight * e.tangent_weight;
  double sum = 0;
  for (size_t v = 0; v < e.reconstruction.size(); ++v) {
    const uint32_t u = e.input_vertex[v];
    const Vec3d d = e.reconstruction[v] - positions[u];
    const double all = squared_norm(d), along = dot(d, normals[u]);
    sum += std::isfinite(along) ? along * along + tau2 * (all - along * along) : all;
  }
  return sum;
}

// WaveletTransform::kAuto: both transforms coded, the better file kept. Which one is better
// depends on the mesh and the rate (on fandisk the plain one at high rates: docs/codec.md), so
// only coding both tells. A transform that fails (a budget below its fixed part) leaves the
// other; if both fail, the lifted one's error is returned.
Result<EncodedMesh> encode_best_transform(const SrHierarchy& hierarchy,
                                          std::span<const Vec3d> positions,
                                          const EncodeOptions& options) {
  EncodeOptions o = options;
  const bool by_error = o.max_bytes > 0;
  o.reconstruct = o.reconstruct || by_error;
  o.transform = WaveletTransform::kLifted;
  auto lifted = Encoder(hierarchy, positions, o).run();
  o.transform = WaveletTransform::kButterfly;
  auto plain = Encoder(hierarchy, positions, o).run();
  if (!plain) return lifted;
  if (!lifted) return plain;
  bool plain_better = plain->file.size() < lifted->file.size();
  if (by_error) {
    const std::vector<Vec3d> normals =
        vertex_normals(positions, level_triangles(hierarchy, hierarchy.levels()));
    plain_better =
        weighted_error(*plain, positions, normals) < weighted_error(*lifted, positions, normals);
  }
  EncodedMesh best = std::move(plain_better ? *plain : *lifted);
  if (!options.reconstruct) best.reconstruction = {};
  // The time of both codings.
  const EncodedMesh::Seconds& other = (plain_better ? *lifted : *plain).seconds;
  best.seconds.base += other.base;
  best.seconds.segment += other.segment;
  best.seconds.analyze += other.analyze;
  best.seconds.entropy += other.entropy;
  best.seconds.allocate += other.allocate;
  best.seconds.total += other.total;
  return best;
}

}  // namespace

Result<EncodedMesh> encode_mesh(const SrHierarchy& hierarchy, std::span<const Vec3d> positions,
                                const EncodeOptions& options) {
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  return arena.execute([&]() -> Result<EncodedMesh> {
    if (options.transform == WaveletTransform::kAuto)
      return encode_best_transform(hierarchy, positions, options);
    return Encoder(hierarchy, positions, options).run();
  });
}

}  // namespace srwave
