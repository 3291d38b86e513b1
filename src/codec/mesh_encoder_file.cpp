// The mesh encoder, its file side: the budget (bytes or PSNR), the base precision, the file's
// assembly, the choice of transform and encode_mesh (mesh_encoder.h; docs/codec.md).
#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "codec/codec_payloads.h"
#include "codec/mesh_encoder.h"
#include "srwave/container.h"
#include "srwave/format.h"
#include "srwave/metrics.h"

namespace srwave::codec {
namespace {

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
  if (!(o.crease_angle_degrees < 180))
    return make_error(ErrorCode::kInvalidArgument,
                      "the crease angle must be below 180 degrees (negative: automatic)");
  if (!(o.min_patch_share >= 0 && o.min_patch_share <= 1))
    return make_error(ErrorCode::kInvalidArgument, "the minimum patch share must be in [0, 1]");
  if (!(o.tangent_weight >= format::kMinTangentWeight && o.tangent_weight <= 1))
    return make_error(ErrorCode::kInvalidArgument, "the tangent weight must be in [1/1024, 1]");
  if (o.layers < 0 || o.layers > 64)
    return make_error(ErrorCode::kInvalidArgument, "layers must be in [0, 64]");
  if (o.transform != WaveletTransform::kLifted && o.transform != WaveletTransform::kButterfly &&
      o.transform != WaveletTransform::kAuto)
    return make_error(ErrorCode::kInvalidArgument, "unknown wavelet transform");
  return Ok{};
}

}  // namespace

uint64_t MeshEncoder::fixed_bytes() const {
  return kContainerFixed + 3 * kChunkIndex + header_.size() + base_.bytes.size() +
         segmentation_bytes_.size() + (o_.rd_table ? kChunkIndex + 2 * layouts_.size() : 0);
}

// Cuts the streams for `budget` bytes of file (UINT64_MAX: all), lays them out in layers and
// writes the container. Fills `out`'s figures when given, and its reconstruction if asked (the
// file is the same either way).
Result<std::string> MeshEncoder::assemble(uint64_t budget, EncodedMesh* out, bool reconstruct) {
  const bool table = o_.rd_table;
  const uint64_t fixed = fixed_bytes();
  const uint64_t per_part = kChunkIndex + (table ? 2 : 0);
  if (budget != UINT64_MAX && budget < fixed + per_part)
    return make_error(ErrorCode::kBudgetTooSmall,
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
      return make_error(ErrorCode::kBudgetTooSmall,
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
        sum.stopped_early = !streams_[s].all_planes;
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

BasePrecision MeshEncoder::choose_base(uint64_t budget, bool* weighed) {
  std::vector<RdCurve> curves;
  bool whole = true;
  for (const CodedStream& s : streams_) {
    curves.push_back(s.curve);
    whole = whole && s.all_planes;
  }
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
  return choose_base_precision(input_h_, base_source(), curves, whole, a, room, base_,
                               tangent_weight_, lifted_, position_bits, normal_bits,
                               &chosen_base_bytes_);
}

void MeshEncoder::write_fixed_chunks() {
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
Status MeshEncoder::encode_coefficient_streams(BasePrecision precision, uint64_t max_bytes) {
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
Result<uint64_t> MeshEncoder::psnr_budget(EncodedMesh* out) {
  auto full = assemble(UINT64_MAX, out);
  if (!full) return full.error();
  const double best = vertex_psnr_db(target_, out->reconstruction, diagonal_);
  if (best < o_.target_psnr)
    return make_error(ErrorCode::kInvalidArgument,
                      fmt::format("a PSNR of {:.2f} dB is above the {:.2f} dB the quantisation "
                                  "floor allows (raise --quantization-bits or --tangent-weight)",
                                  o_.target_psnr, best));
  uint64_t lo = 0, hi = full->size();
  while (hi - lo > std::max<uint64_t>(16, hi / 256)) {
    const uint64_t mid = lo + (hi - lo) / 2;
    auto trial = assemble(mid, out);
    if (trial && vertex_psnr_db(target_, out->reconstruction, diagonal_) >= o_.target_psnr)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

Result<EncodedMesh> MeshEncoder::run() {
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
  out.crease_angle_degrees = crease_angle_;
  out.base_position_bits = base_.position_bits;
  out.base_normal_bits = base_.normal_bits;
  out.lifted = lifted_;
  seconds_.total = seconds_since(start);
  out.seconds = seconds_;
  return out;
}

namespace {

// The error of a reconstruction against the caller's positions as the allocation weighs it:
// along the SR input's vertex normal in full, within the tangent plane times τ^2 (a tangential
// error barely moves the surface: EncodeOptions::tangent_weight); in full where the normal
// vanishes. Infinite if not finite (that candidate loses).
double weighted_error(const EncodedMesh& e, std::span<const Vec3d> positions,
                      std::span<const Vec3d> normals) {
  const double tau2 = e.tangent_weight * e.tangent_weight;
  double sum = 0;
  for (size_t v = 0; v < e.reconstruction.size(); ++v) {
    const uint32_t u = e.input_vertex[v];
    const Vec3d d = e.reconstruction[v] - positions[u];
    const double all = squared_norm(d);
    if (!(squared_norm(normals[u]) > 0)) {
      sum += all;
      continue;
    }
    const double along = dot(d, normals[u]);
    sum += along * along + tau2 * (all - along * along);
  }
  return std::isfinite(sum) ? sum : INFINITY;
}

// Whether every stream of a file is whole (the budget did not cut it).
bool whole_streams(const EncodedMesh& e) {
  return std::all_of(e.streams.begin(), e.streams.end(), [](const StreamSummary& s) {
    return !s.stopped_early && s.coded_bytes == s.full_bytes;
  });
}

// WaveletTransform::kAuto: both transforms coded, the better file kept. Which one is better
// depends on the mesh and the rate (on fandisk the plain one at high rates: docs/codec.md), so
// only coding both tells. Under a byte budget that cuts a stream the smaller weighted error
// wins, else (both whole: no budget, a PSNR target or a budget they fit in) the smaller file.
// A transform whose budget is below its fixed part (kBudgetTooSmall: the base mesh differs)
// leaves the other; any other error is returned.
Result<EncodedMesh> encode_best_transform(const SrHierarchy& hierarchy,
                                          std::span<const Vec3d> positions,
                                          const EncodeOptions& options) {
  const auto start = Clock::now();
  EncodeOptions o = options;
  o.reconstruct = o.reconstruct || o.max_bytes > 0;
  const std::vector<Vec3d> normals =
      o.max_bytes > 0 ? vertex_normals(positions, level_triangles(hierarchy, hierarchy.levels()))
                      : std::vector<Vec3d>{};
  // A candidate's error, and its reconstruction dropped when the caller did not ask for it (so
  // only one is held at a time).
  auto code = [&](WaveletTransform t, double* error) {
    o.transform = t;
    auto e = MeshEncoder(hierarchy, positions, o).run();
    if (e && !normals.empty()) *error = weighted_error(*e, positions, normals);
    if (e && !options.reconstruct) e->reconstruction = {};
    return e;
  };
  double lifted_error = 0, plain_error = 0;
  auto lifted = code(WaveletTransform::kLifted, &lifted_error);
  if (!lifted && lifted.error().code != ErrorCode::kBudgetTooSmall) return lifted;
  auto plain = code(WaveletTransform::kButterfly, &plain_error);
  if (!plain && plain.error().code != ErrorCode::kBudgetTooSmall) return plain;
  if (!plain) return lifted;
  if (!lifted) return plain;
  const bool by_size = o.max_bytes == 0 || (whole_streams(*lifted) && whole_streams(*plain));
  const bool plain_better =
      by_size ? plain->file.size() < lifted->file.size() : plain_error < lifted_error;
  EncodedMesh best = std::move(plain_better ? *plain : *lifted);
  // The time of both codings (the steps summed, the total from the start).
  const EncodedMesh::Seconds& other = (plain_better ? *lifted : *plain).seconds;
  best.seconds.base += other.base;
  best.seconds.segment += other.segment;
  best.seconds.analyze += other.analyze;
  best.seconds.entropy += other.entropy;
  best.seconds.allocate += other.allocate;
  best.seconds.total = seconds_since(start);
  return best;
}

}  // namespace
}  // namespace srwave::codec

namespace srwave {

Result<EncodedMesh> encode_mesh(const SrHierarchy& hierarchy, std::span<const Vec3d> positions,
                                const EncodeOptions& options) {
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  return arena.execute([&]() -> Result<EncodedMesh> {
    if (options.transform == WaveletTransform::kAuto)
      return codec::encode_best_transform(hierarchy, positions, options);
    return codec::MeshEncoder(hierarchy, positions, options).run();
  });
}

}  // namespace srwave
