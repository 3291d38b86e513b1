// The mesh encoder's state and steps, shared by its two files: mesh_encoder.cpp (base mesh,
// patches, analysis, entropy coding) and mesh_encoder_file.cpp (budget, base precision, file
// assembly, the transform choice, encode_mesh). Internal: include/srwave/mesh_codec.h is the API.
#pragma once

#include <chrono>
#include <span>
#include <string>
#include <vector>

#include "codec/base_mesh_coder.h"
#include "codec/base_precision.h"
#include "codec/bitplane_coder.h"
#include "codec/patch_streams.h"
#include "codec/rate_allocation.h"
#include "patch/patch_transform.h"
#include "srwave/mesh_codec.h"

namespace srwave::codec {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr uint64_t kChunkIndex = 10;  // a typical index entry (the fit loop corrects it)

struct CodedStream {
  const StreamLayout* layout = nullptr;
  EncodedCoefficients encoded;
  RdCurve curve;
  bool all_planes = false;  // coded to its last pass (not stopped early for a budget)
};

class MeshEncoder {
 public:
  MeshEncoder(const SrHierarchy& h, std::span<const Vec3d> positions, const EncodeOptions& o)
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
  double crease_angle_ = 0;  // of the crease patches (0: the roughness segmentation)
  std::vector<StreamLayout> layouts_;
  std::vector<CodedStream> streams_;
  std::vector<uint8_t> header_, segmentation_bytes_;
  EncodedMesh::Seconds seconds_;
};

}  // namespace srwave::codec
