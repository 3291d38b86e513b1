// The mesh encoder, its analysis side: base mesh, patches, coefficients, closed loop and
// entropy coding (mesh_encoder.h; include/srwave/mesh_codec.h, docs/codec.md).
#include "codec/mesh_encoder.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "codec/codec_payloads.h"
#include "hierarchy/fresh_array.h"

namespace srwave::codec {
namespace {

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

}  // namespace

// Codes the base mesh; a new base that Draco orders like the previous one keeps the hierarchy
// and everything built on it (only the coefficients depend on the quantised positions).
Status MeshEncoder::prepare_base(BasePrecision precision) {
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

Status MeshEncoder::prepare_patches() {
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
  auto roughness = [&]() -> Result<Segmentation> {
    SegmentOptions so = o_.segment;
    if (so.level < 0) so.level = std::max(levels - 3, 0);
    if (so.level >= levels)
      return make_error(
          ErrorCode::kInvalidArgument,
          fmt::format("segmentation level {} needs more than {} levels", so.level, levels));
    if (o_.min_patch_share > 0)
      so.min_patch_faces = std::max(
          so.min_patch_faces, static_cast<size_t>(o_.min_patch_share * h.face_count[so.level]));
    return segment(h, global_detail, so);
  };
  // Crease patches (level 0) ignore the roughness segmentation's options. The automatic choice
  // keeps the roughness segmentation where its creases bound no patch.
  const bool automatic = o_.crease_angle_degrees < 0;
  crease_angle_ = automatic ? automatic_crease_angle(h, target_) : o_.crease_angle_degrees;
  std::optional<Result<Segmentation>> seg;
  if (crease_angle_ > 0) {
    seg = segment_by_creases(h, target_, crease_angle_);
    if (*seg && automatic && (*seg)->patch_count() == 1) crease_angle_ = 0, seg.reset();
  }
  if (!seg) seg = roughness();
  if (!*seg) return seg->error();
  segmentation_ = std::move(seg->value());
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
void MeshEncoder::prepare_coefficients() {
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
void MeshEncoder::closed_loop() {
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

// Codes the streams pass by pass, all together, and stops (under a budget) once the budget's
// allocation leaves at least one nonempty pass uncut at the end of every stream still open: the
// passes after that cannot be taken (the weights make a pass worth about the same per byte in
// every stream, and later passes of a stream are worth less than earlier ones), and the pass
// the allocation does not reach still offers its bytes to the base precision's choice and to
// the partial segment.
Status MeshEncoder::entropy_code(uint64_t max_bytes) {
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
  // passes[s]: passes to code for stream s in this round.
  auto code = [&](const std::vector<int>& passes) {
    tbb::parallel_for(size_t{0}, n, [&](size_t s) {
      for (int k = 0; k < passes[s] && coders[s].next_pass() >= 0; ++k) coders[s].code_pass();
    });
  };
  std::vector<int> passes(n, 0);
  if (max_bytes == UINT64_MAX || o_.code_streams_whole) {
    passes.assign(n, std::numeric_limits<int>::max());
    code(passes);
  } else {
    int top = -1;
    for (const StreamEncoder& c : coders) top = std::max(top, c.next_pass());
    for (int k = top; k >= 0; --k) {
      uint64_t total = 0;
      for (size_t s = 0; s < n; ++s) {
        passes[s] = coders[s].next_pass() == k;
        total += coders[s].bytes_bound();
      }
      if (total >= max_bytes) break;
      code(passes);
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
        // The bytes before the last nonempty pass.
        const auto& points = coders[s].coded().truncation_points;
        size_t k = points.size() - 1;
        while (k > 0 && points[k - 1].bytes == points.back().bytes) --k;
        const uint64_t margin = k > 0 ? points[k - 1].bytes : 0;
        passes[s] = coders[s].next_pass() >= 0 && a.stream_bytes(curves, s) > margin;
        more = more || passes[s];
      }
      if (!more) break;
      code(passes);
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

std::vector<Vec3d> MeshEncoder::reconstruct_cut(const std::vector<uint64_t>& keep) {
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

}  // namespace srwave::codec
