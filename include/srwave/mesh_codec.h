// The srwave mesh codec: an SR mesh in, a .srw file out, and back, progressively.
//
// Encoder: the base mesh is coded with Draco (its quantisation moves only the base vertices: the
// wavelet coefficients are computed against the quantised base), the SR mesh is segmented by
// roughness into patches of a coarse level c, transformed patch by patch with a border rule,
// its coefficients are taken to local frames computed from the decoder's own reconstruction,
// weighted per level by the synthesis gain (the tangential components also by the tangent weight
// τ: the normal ones, which move the surface, come first) and coded in one embedded bit-plane
// stream per patch (plus a global stream for levels <= c and a border stream). A Lagrangian
// search picks where to cut each stream so the file meets the budget with the least estimated
// distortion; the cut streams are laid out in quality layers, so every prefix of the file decodes.
//
// docs/codec.md explains the design and the measurements, docs/format.md specifies the bytes.
//
// Based on: C. Roudet, "A region-based progressive coding of semi-regular 3D meshes for
// view-dependent transmission", 2010 (patches, border rules, independent patch streams);
// F. Payan, M. Antonini, "An efficient bit allocation for compressing normal meshes with an
// error-driven quantization", CAGD 2005 (weighting each level by the synthesis gain of the
// non-orthogonal Butterfly transform); D. Taubman, "EBCOT", IEEE TIP 2000 (post-compression
// rate-distortion optimisation over truncation points, quality layers).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "srwave/hierarchy.h"
#include "srwave/patch.h"
#include "srwave/result.h"
#include "srwave/segment.h"
#include "srwave/vec3.h"

namespace srwave {

enum class WaveletTransform : uint8_t {
  kLifted,     // the lifted Butterfly (the default)
  kButterfly,  // the plain Butterfly (`--no-update`)
  // Both, and the one kept that leaves the smaller error against the SR input under a byte
  // budget that cuts a stream (the normal error plus τ^2 times the tangential one, as the
  // allocation weighs them), else (no budget, a PSNR target, or a budget both whole streams fit
  // in) the smaller file; ties go to the lifted one.
  kAuto,
};

struct EncodeOptions {
  BorderRule border = BorderRule::kPBSym;
  SegmentOptions segment;  // level -1: automatic (J - 3, at least 0), clusters 2
  // Patches with fewer faces than this share of the segmented level merge into a neighbour (on
  // top of segment.min_patch_faces): every patch adds a border whose rule costs rate, so a few
  // large patches compress better than many small ones. 0: segment.min_patch_faces alone.
  double min_patch_share = 1.0 / 16;
  // > 0: patches between creases instead of the roughness segmentation (segment_by_creases: base
  // edges whose finest edges bend by more than this many degrees bound them; level 0, one
  // cluster); with the PB border rule the transform then predicts along the creases, never
  // across them. Meant for SR meshes whose base edges follow the creases
  // (RemeshOptions::crease_angle_degrees); segment.* and min_patch_share do not apply. 0: the
  // roughness segmentation. Negative, the default: automatic_crease_angle (segment.h), which
  // finds the long crease chains such a remeshing leaves on the base edges of a CAD part, and
  // none on other meshes.
  double crease_angle_degrees = -1;
  // Quantisation floor: the finest level's step is q = bbox diagonal / 2^quantization_bits;
  // coarser levels get q / w_j (w_j: synthesis gain weight). Everything is coded down to it.
  int quantization_bits = 16;
  // τ: the tangent and bitangent components of every coefficient are coded times w_j·τ, the
  // normal times w_j. A tangential move of an SR vertex barely moves the surface, so τ < 1 spends
  // the bytes on the normal components first (their tangential floor is q / τ). Stored as f32,
  // in [1/1024, 1]; docs/codec.md, step 5, has the measurements behind the default.
  double tangent_weight = 0.125;
  // Draco quantisation of the base mesh (raised if vertices would merge). 0: automatic, one of
  // 8, 9, 10, 11, 12, 14, 16 chosen by the rate allocation's slope (docs/codec.md, step 2).
  int base_position_bits = 0;
  // Normal refinement of the base (container version 6): each base vertex moves along its normal
  // by a multiple of Draco's step / 2^k, so the normal has the precision of bits + k for about
  // k bits a vertex (docs/codec.md, step 2). -1: automatic, 0 or round(log2(1/τ)) chosen with
  // the Draco bits; 0: none; else k, at most 8.
  int base_normal_bits = -1;
  // kLifted, the lifted Butterfly (container version 7 with one stream, 8 with several): an
  // update step gives every even vertex a share of its edges' details, so each coarse level is a
  // local average of the finer one rather than a subsample (docs/wavelet.md). With several
  // streams only the details of a vertex's own stream update it, so patches still decode alone.
  // kButterfly: the plain Butterfly. kAuto: both, and the better file kept (twice the time).
  WaveletTransform transform = WaveletTransform::kLifted;
  // Budgets (at most one): the file's size in bytes, or the smallest file whose PSNR against the
  // SR input (vertex RMS, bbox-diagonal peak) reaches target_psnr. None: the whole stream.
  uint64_t max_bytes = 0;
  double target_psnr = 0;
  int layers = 0;                       // quality layers; 0: automatic from the coded size
  bool rd_table = true;                 // write the chunk of estimated distortions (`srwave info`)
  uint32_t reference_vertex_count = 0;  // vertices of the user's original mesh (bits per vertex)
  int threads = 0;                      // 0: all cores; results are the same for any count
  bool reconstruct = true;  // fill EncodedMesh::reconstruction (false: left empty, same file)
  // Under a budget, code every stream whole before cutting (slower): the reference the encoder's
  // early stop is measured against (docs/codec.md, step 6).
  bool code_streams_whole = false;
};

// One coefficient stream of a file: the global levels, the patch borders, or one patch.
struct StreamSummary {
  uint32_t stream = 0;  // kGlobalStream, kBorderStream or a patch id
  uint32_t entries = 0;
  int cluster = -1;               // patches only
  uint64_t coded_bytes = 0;       // bytes written to the file
  uint64_t full_bytes = 0;        // bytes the encoder coded (encoder only): the whole stream
  bool stopped_early = false;     // unless the encoder stopped it for the budget (encoder only)
  double initial_distortion = 0;  // estimated weighted squared error with no data
  double distortion = 0;          // estimated after the coded bytes
};

struct EncodedMesh {
  std::string file;  // the .srw bytes
  // The decoder's hierarchy (its base vertex and face order come from Draco) and what decoding
  // the whole file gives, in that hierarchy's vertex order (empty unless options.reconstruct).
  SrHierarchy hierarchy;
  std::vector<Vec3d> reconstruction;
  std::vector<Vec3d> sr_positions;     // the SR input in the same order (base vertices quantised)
  std::vector<uint32_t> input_vertex;  // per vertex: the vertex id of the caller's hierarchy
  uint32_t patch_count = 0;
  int segmentation_level = 0;
  double step = 0;
  std::vector<double> level_weights;  // w_j, j = 1..J
  double tangent_weight = 1;          // τ as stored (f32)
  double crease_angle_degrees = 0;    // crease patches' angle (after the automatic choice; 0: none)
  int base_position_bits = 0, base_normal_bits = 0;  // the base mesh's precision (chosen)
  bool lifted = false;  // the lifted Butterfly was used (EncodeOptions::transform)
  uint64_t header_bytes = 0, base_bytes = 0, segmentation_bytes = 0, coefficient_bytes = 0,
           container_bytes = 0;  // container: magic, index and the distortion table
  std::vector<StreamSummary> streams;
  int layers = 0;
  double estimated_distortion = 0;  // weighted squared error the cut streams leave
  struct Seconds {
    double base = 0, segment = 0, analyze = 0, entropy = 0, allocate = 0, total = 0;
  } seconds;
};

// `positions` are the SR mesh's, in `hierarchy` order. Fails on non-finite positions, bad
// options, a budget below the fixed part (header, base mesh, segmentation: kBudgetTooSmall) or a
// target PSNR the quantisation floor cannot reach.
Result<EncodedMesh> encode_mesh(const SrHierarchy& hierarchy, std::span<const Vec3d> positions,
                                const EncodeOptions& options = {});

enum class UndecodedPrediction : uint8_t {
  kButterfly,  // patches without data: the border rule's Butterfly prediction (zero details)
  kMidpoint,   // canonical quadrisection (midpoints), the paper's "no prediction"
};

struct PatchBudget {
  uint32_t patch = 0;
  uint64_t bytes = UINT64_MAX;  // UINT64_MAX: all it has
};

struct DecodeOptions {
  uint64_t max_bytes = UINT64_MAX;  // decode only this prefix of the file
  // Per-patch byte budgets (patches not listed get default_patch_bytes). The global and the
  // border streams are always decoded as far as the file goes.
  std::vector<PatchBudget> patch_bytes;
  uint64_t default_patch_bytes = UINT64_MAX;
  UndecodedPrediction undecoded = UndecodedPrediction::kButterfly;
  uint64_t max_faces = uint64_t{1} << 26;  // refuse files that would decode to more faces
  int threads = 0;
};

struct DecodedMesh {
  SrHierarchy hierarchy;
  std::vector<Vec3d> positions;  // every level, hierarchy order
  BorderRule border = BorderRule::kPBSym;
  int segmentation_level = 0;
  std::vector<uint32_t> face_patch;  // per face of the segmentation level
  std::vector<uint8_t> patch_cluster;
  std::vector<StreamSummary> streams;  // coded_bytes: bytes decoded
  uint64_t bytes_used = 0;             // of the file prefix
  bool truncated = false;              // the prefix ends before the file does
  uint32_t reference_vertex_count = 0;
  struct Seconds {
    double parse = 0, entropy = 0, synthesis = 0, total = 0;
  } seconds;

  TriMesh mesh() const { return finest_mesh(hierarchy, positions); }
};

// Decodes a whole .srw file or any prefix of one that holds the header, the base mesh and the
// segmentation. Never throws; damaged or hostile bytes give an error naming `name`.
Result<DecodedMesh> decode_mesh(std::span<const uint8_t> file, const DecodeOptions& options = {},
                                const std::string& name = "file");

// A prefix decoded by a ProgressiveDecoder: the positions and what was decoded, without the
// model they refine (the decoder keeps it).
struct DecodedPositions {
  std::vector<Vec3d> positions;        // every level, the decoder's hierarchy order
  std::vector<StreamSummary> streams;  // coded_bytes: bytes decoded
  uint64_t bytes_used = 0;             // of the prefix
  bool truncated = false;              // the prefix ends before the file does
  struct Seconds {
    double parse = 0, entropy = 0, synthesis = 0, total = 0;  // parse: the container only
  } seconds;
};

// Decoding one file again and again as more of it arrives (a streaming client) or with other
// patch budgets (view-dependent refinement). open() parses what the fixed chunks hold once: the
// header, the base mesh and its hierarchy, the segmentation, the patch transform's stencils and
// the stream layouts, most of a one-shot decode_mesh's time on large meshes. decode() then runs
// only the entropy decoding and the synthesis of a prefix; it gives exactly the positions that
// decode_mesh gives for that prefix and those options. A prefix whose fixed chunks differ from
// the opened ones (another file) is an error.
class ProgressiveDecoder {
 public:
  // `prefix`: any prefix of the file that holds the header, base mesh and segmentation chunks;
  // options.max_faces and options.threads apply.
  static Result<ProgressiveDecoder> open(std::span<const uint8_t> prefix,
                                         const DecodeOptions& options = {},
                                         const std::string& name = "file");
  ProgressiveDecoder(ProgressiveDecoder&&) noexcept;
  ProgressiveDecoder& operator=(ProgressiveDecoder&&) noexcept;
  ~ProgressiveDecoder();

  // Decodes `prefix` (options.max_bytes cuts it further; the patch budgets, the prediction of
  // undecoded patches and the threads apply). Never throws. The decoder is not changed: calls may
  // run concurrently.
  Result<DecodedPositions> decode(std::span<const uint8_t> prefix,
                                  const DecodeOptions& options = {}) const;

  const SrHierarchy& hierarchy() const;
  BorderRule border() const;
  int segmentation_level() const;
  std::span<const uint32_t> face_patch() const;  // per face of the segmentation level
  std::span<const uint8_t> patch_cluster() const;
  uint32_t reference_vertex_count() const;
  double open_seconds() const;  // what open() took

 private:
  struct State;
  explicit ProgressiveDecoder(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

// What `srwave info` shows of a .srw file without decoding the coefficients.
struct FileSummary {
  uint16_t container_version = 0;
  uint64_t file_bytes = 0;
  int levels = 0;
  uint32_t base_vertices = 0, base_faces = 0, vertices = 0, faces = 0;
  uint32_t reference_vertex_count = 0;
  BorderRule border = BorderRule::kPBSym;
  int segmentation_level = 0;
  uint32_t patch_count = 0;
  int clusters = 0;
  double step = 0;
  std::vector<double> level_weights;
  double tangent_weight = 1;   // 1 in version 2 files
  int base_position_bits = 0;  // Draco's (informative)
  int base_normal_bits = 0;    // normal refinement (version 6; 0: none)
  bool lifted = false;         // the lifted Butterfly (versions 7 and 8)
  uint64_t header_bytes = 0, base_bytes = 0, segmentation_bytes = 0;
  std::vector<StreamSummary> streams;
  struct Part {
    uint32_t stream = 0;
    uint16_t layer = 0;
    uint64_t offset = 0, bytes = 0;
    double distortion = -1;  // estimated after the part (-1: no distortion table)
  };
  std::vector<Part> parts;  // coefficient chunks in file order
};
Result<FileSummary> summarize_mesh_file(std::span<const uint8_t> file,
                                        const std::string& name = "file");

}  // namespace srwave
