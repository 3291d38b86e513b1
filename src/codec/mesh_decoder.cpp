// The mesh decoder and the file summary: .srw -> SR mesh (include/srwave/mesh_codec.h).
#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <map>
#include <optional>

#include "codec/base_mesh_coder.h"
#include "codec/codec_payloads.h"
#include "codec/patch_streams.h"
#include "hierarchy/fresh_array.h"
#include "patch/patch_transform.h"
#include "srwave/container.h"
#include "srwave/mesh_codec.h"

namespace srwave {
namespace {

using namespace codec;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The fixed chunks and the coefficient parts of a container, structurally checked.
struct FileLayout {
  ContainerView view;
  const ChunkView* header = nullptr;
  const ChunkView* base = nullptr;
  const ChunkView* segmentation = nullptr;
  const ChunkView* distortion = nullptr;
  std::vector<const ChunkView*> parts;  // coefficient chunks in file order
};

Result<FileLayout> read_layout(std::span<const uint8_t> file, const std::string& name) {
  auto view = read_container(file, name);
  if (!view) return view.error();
  if (view->version < 2)
    return make_error(ErrorCode::kUnsupported,
                      name + ": a version-1 container holds no codec payloads");
  FileLayout out;
  out.view = std::move(view.value());
  auto fail = [&](const std::string& what) {
    return make_error(ErrorCode::kCorrupt, fmt::format("{}: {}", name, what));
  };
  const auto& chunks = out.view.chunks;
  if (chunks.size() < 3 || chunks[0].type != ChunkType::kHeader ||
      chunks[1].type != ChunkType::kBaseMesh || chunks[2].type != ChunkType::kSegmentation)
    return fail("the file must start with the header, base mesh and segmentation chunks");
  out.header = &chunks[0];
  out.base = &chunks[1];
  out.segmentation = &chunks[2];
  std::map<uint32_t, int> last_part;
  for (size_t i = 3; i < chunks.size(); ++i) {
    const ChunkView& c = chunks[i];
    if (c.type == ChunkType::kCoefficients) {
      if (out.distortion) return fail("coefficient chunk after the distortion table");
      auto it = last_part.find(c.stream);
      if (it != last_part.end() && c.part <= it->second)
        return fail(fmt::format("parts of stream {} out of order", c.stream));
      last_part[c.stream] = c.part;
      out.parts.push_back(&c);
    } else if (c.type == ChunkType::kRateDistortion && !out.distortion) {
      out.distortion = &c;
    } else {
      return fail(fmt::format("unexpected chunk {} of type {}", i, static_cast<int>(c.type)));
    }
  }
  for (const ChunkView* c : {out.header, out.base, out.segmentation})
    if (c->state != ChunkState::kComplete)
      return make_error(ErrorCode::kParse,
                        fmt::format("{}: the file ends before the {} is complete", name,
                                    c == out.header ? "codec header"
                                    : c == out.base ? "base mesh"
                                                    : "segmentation"));
  return out;
}

struct Model {
  CodecHeader header;
  DecodedBase base;
  SegmentationPayload segmentation;
  PatchTransform transform;
};

Result<Model> read_model(const FileLayout& layout, uint64_t max_faces, const std::string& name) {
  auto named = [&](const Error& e) { return make_error(e.code, name + ": " + e.message); };
  Model m;
  auto header = read_codec_header(layout.header->bytes, layout.view.version);
  if (!header) return named(header.error());
  m.header = std::move(header.value());
  auto base = decode_base_mesh(layout.base->bytes, m.header.base_vertices, m.header.base_faces,
                               m.header.levels, max_faces, m.header.base_normal_bits,
                               m.header.base_normal_step);
  if (!base) return named(base.error());
  m.base = std::move(base.value());
  const SrHierarchy& h = m.base.hierarchy;
  auto seg =
      read_segmentation(layout.segmentation->bytes, static_cast<uint32_t>(h.base_triangles.size()),
                        m.header.segmentation_level);
  if (!seg) return named(seg.error());
  m.segmentation = std::move(seg.value());
  // Its stencil table comes after (parse).
  auto t = patch_transform_without_stencils(h, m.header.segmentation_level,
                                            m.segmentation.face_patch, m.header.border);
  if (!t) return named(Error{ErrorCode::kCorrupt, t.error().message});
  m.transform = std::move(t.value());
  return m;
}

uint64_t patch_budget(const DecodeOptions& o, uint32_t stream) {
  if (stream == kGlobalStream || stream == kBorderStream) return UINT64_MAX;
  for (const PatchBudget& b : o.patch_bytes)
    if (b.patch == stream) return b.bytes;
  return o.default_patch_bytes;
}

// What the fixed chunks give: everything but the coefficients.
struct Parsed {
  Model model;
  std::vector<StreamLayout> streams;
  std::map<uint32_t, size_t> slot;  // stream id -> index in `streams`
  uint16_t version = 0;             // of the container
};

// `stencils`: the patch transform's table too (a summary needs only the streams).
Result<Parsed> parse(const FileLayout& layout, uint64_t max_faces, const std::string& name,
                     bool stencils = true) {
  auto model = read_model(layout, max_faces, name);
  if (!model) return model.error();
  Parsed p;
  p.model = std::move(model.value());
  const SrHierarchy& h = p.model.base.hierarchy;
  PatchTransform& transform = p.model.transform;
  if (stencils) build_patch_stencils(h, transform);
  p.streams = stream_layouts(h, transform);
  p.version = layout.view.version;
  // Before version 8 the update mixed the details of all streams into their even vertices: an
  // encoder used it only with one stream. Since, each stream updates its own vertices.
  if (p.model.header.lifted && p.streams.size() > 1 && p.version < 8)
    return make_error(ErrorCode::kCorrupt,
                      fmt::format("{}: lifted transform with {} streams in a version {} file (at "
                                  "most one before version 8)",
                                  name, p.streams.size(), p.version));
  for (size_t s = 0; s < p.streams.size(); ++s) p.slot[p.streams[s].id] = s;
  return p;
}

// Entropy decoding and synthesis of the coefficient parts of `layout` (a prefix of the file
// `p` was parsed from).
Result<DecodedPositions> decode_parts(const Parsed& p, const FileLayout& layout,
                                      const DecodeOptions& o, const std::string& name) {
  const SrHierarchy& h = p.model.base.hierarchy;
  const std::vector<StreamLayout>& streams = p.streams;
  // Each stream's bytes: its parts in order, up to the first that is not complete.
  std::vector<std::vector<uint8_t>> bytes(streams.size());
  std::vector<bool> stopped(streams.size(), false);
  for (const ChunkView* c : layout.parts) {
    auto it = p.slot.find(c->stream);
    if (it == p.slot.end())
      return make_error(ErrorCode::kCorrupt,
                        fmt::format("{}: coefficient chunk of unknown stream {}", name, c->stream));
    const size_t s = it->second;
    if (stopped[s]) continue;
    std::vector<uint8_t>& b = bytes[s];
    const uint64_t budget = patch_budget(o, c->stream);
    const size_t room =
        budget > b.size() ? std::min<uint64_t>(budget - b.size(), c->bytes.size()) : 0;
    b.insert(b.end(), c->bytes.begin(), c->bytes.begin() + room);
    if (c->state != ChunkState::kComplete || room < c->bytes.size()) stopped[s] = true;
  }
  DecodedPositions out;
  auto t = Clock::now();
  std::vector<std::span<const uint8_t>> spans(bytes.begin(), bytes.end());
  const srwave::detail::FreshArray<Vec3d> local(h.total_vertex_count());  // zeros
  auto decoded = decode_streams(streams, spans,
                                {.step = p.model.header.step,
                                 .rounding = p.model.header.rounding,
                                 .version3_coding = p.version >= 3,
                                 .neighbour_contexts = p.version >= 4,
                                 .quiet_groups = p.version >= 5},
                                local.span());
  if (!decoded) return make_error(ErrorCode::kCorrupt, name + ": " + decoded.error().message);
  out.seconds.entropy = seconds_since(t);

  t = Clock::now();
  const PatchTransform& transform = p.model.transform;
  Stencils midpoint;
  const Stencils* stencils = &transform.stencils;
  if (o.undecoded == UndecodedPrediction::kMidpoint) {
    std::vector<bool> lazy(transform.patch_count, false);
    bool any = false;
    for (size_t s = 0; s < streams.size(); ++s)
      if (streams[s].id < transform.patch_count && bytes[s].empty())
        lazy[streams[s].id] = any = true;
    if (any) {
      midpoint = with_midpoint_rows(h, transform, lazy);
      stencils = &midpoint;
    }
  }
  const std::vector<double> level_weights(p.model.header.level_weights.begin(),
                                          p.model.header.level_weights.end());
  const std::vector<Vec3d> weights =
      component_weights(level_weights, p.model.header.tangent_weight);
  LiftingOptions lifting{.threads = o.threads, .update = p.model.header.lifted};
  if (lifting.update && streams.size() > 1) lifting.update_streams = transform.vertex_stream;
  out.positions = reconstruct_positions(h, transform, *stencils, p.model.base.base_positions,
                                        local.span(), weights, lifting);
  out.seconds.synthesis = seconds_since(t);

  for (size_t s = 0; s < streams.size(); ++s) {
    StreamSummary sum;
    sum.stream = streams[s].id;
    sum.entries = static_cast<uint32_t>(streams[s].vertices.size());
    if (sum.stream < transform.patch_count)
      sum.cluster = p.model.segmentation.patch_cluster[sum.stream];
    sum.coded_bytes = bytes[s].size();
    out.streams.push_back(sum);
  }
  out.truncated = layout.view.truncated;
  return out;
}

std::span<const uint8_t> prefix_of(std::span<const uint8_t> file, const DecodeOptions& o) {
  return file.first(std::min<uint64_t>(o.max_bytes, file.size()));
}

Result<DecodedMesh> decode(std::span<const uint8_t> file, const DecodeOptions& o,
                           const std::string& name) {
  const auto start = Clock::now();
  const std::span<const uint8_t> prefix = prefix_of(file, o);
  auto layout = read_layout(prefix, name);
  if (!layout) return layout.error();
  auto parsed = parse(*layout, o.max_faces, name);
  if (!parsed) return parsed.error();
  const double parse_seconds = seconds_since(start);
  auto decoded = decode_parts(*parsed, *layout, o, name);
  if (!decoded) return decoded.error();
  DecodedMesh out;
  out.positions = std::move(decoded->positions);
  out.streams = std::move(decoded->streams);
  out.seconds.parse = parse_seconds;
  out.seconds.entropy = decoded->seconds.entropy;
  out.seconds.synthesis = decoded->seconds.synthesis;
  out.bytes_used = prefix.size();
  out.truncated = decoded->truncated;
  Model& model = parsed->model;
  out.border = model.header.border;
  out.segmentation_level = model.header.segmentation_level;
  out.face_patch = std::move(model.segmentation.face_patch);
  out.patch_cluster = std::move(model.segmentation.patch_cluster);
  out.reference_vertex_count = model.header.reference_vertex_count;
  out.hierarchy = std::move(model.base.hierarchy);
  out.seconds.total = seconds_since(start);
  return out;
}

template <class F>
auto in_arena(int threads, F&& f) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  return arena.execute(std::forward<F>(f));
}

}  // namespace

Result<DecodedMesh> decode_mesh(std::span<const uint8_t> file, const DecodeOptions& options,
                                const std::string& name) {
  return in_arena(options.threads, [&] { return decode(file, options, name); });
}

namespace {
// The header, base mesh and segmentation chunks, in that order.
std::array<const ChunkView*, 3> fixed_chunks(const FileLayout& layout) {
  return {layout.header, layout.base, layout.segmentation};
}
}  // namespace

struct ProgressiveDecoder::State {
  Parsed parsed;
  std::string name;
  std::array<std::vector<uint8_t>, 3> fixed;  // their payloads (fixed_chunks' order)
  double open_seconds = 0;

  // The prefix's fixed chunks are byte for byte the opened ones: the parsed model is its file's.
  bool same_file(const FileLayout& layout) const {
    const auto chunks = fixed_chunks(layout);
    for (size_t k = 0; k < chunks.size(); ++k)
      if (!std::ranges::equal(chunks[k]->bytes, fixed[k])) return false;
    return true;
  }
};

ProgressiveDecoder::ProgressiveDecoder(std::unique_ptr<State> state) : s_(std::move(state)) {}
ProgressiveDecoder::ProgressiveDecoder(ProgressiveDecoder&&) noexcept = default;
ProgressiveDecoder& ProgressiveDecoder::operator=(ProgressiveDecoder&&) noexcept = default;
ProgressiveDecoder::~ProgressiveDecoder() = default;

Result<ProgressiveDecoder> ProgressiveDecoder::open(std::span<const uint8_t> prefix,
                                                    const DecodeOptions& options,
                                                    const std::string& name) {
  return in_arena(options.threads, [&]() -> Result<ProgressiveDecoder> {
    const auto start = Clock::now();
    auto layout = read_layout(prefix_of(prefix, options), name);
    if (!layout) return layout.error();
    auto parsed = parse(*layout, options.max_faces, name);
    if (!parsed) return parsed.error();
    auto state = std::make_unique<State>();
    state->parsed = std::move(parsed.value());
    state->name = name;
    const auto chunks = fixed_chunks(*layout);
    for (size_t k = 0; k < chunks.size(); ++k)
      state->fixed[k].assign(chunks[k]->bytes.begin(), chunks[k]->bytes.end());
    state->open_seconds = seconds_since(start);
    return ProgressiveDecoder(std::move(state));
  });
}

Result<DecodedPositions> ProgressiveDecoder::decode(std::span<const uint8_t> file,
                                                    const DecodeOptions& options) const {
  return in_arena(options.threads, [&]() -> Result<DecodedPositions> {
    const auto start = Clock::now();
    const std::span<const uint8_t> prefix = prefix_of(file, options);
    auto layout = read_layout(prefix, s_->name);
    if (!layout) return layout.error();
    if (!s_->same_file(*layout))
      return make_error(ErrorCode::kInvalidArgument,
                        s_->name + ": not a prefix of the file this decoder was opened on");
    const double parse_seconds = seconds_since(start);
    auto out = decode_parts(s_->parsed, *layout, options, s_->name);
    if (!out) return out.error();
    out->bytes_used = prefix.size();
    out->seconds.parse = parse_seconds;
    out->seconds.total = seconds_since(start);
    return out;
  });
}

const SrHierarchy& ProgressiveDecoder::hierarchy() const {
  return s_->parsed.model.base.hierarchy;
}
BorderRule ProgressiveDecoder::border() const {
  return s_->parsed.model.header.border;
}
int ProgressiveDecoder::segmentation_level() const {
  return s_->parsed.model.header.segmentation_level;
}
std::span<const uint32_t> ProgressiveDecoder::face_patch() const {
  return s_->parsed.model.segmentation.face_patch;
}
std::span<const uint8_t> ProgressiveDecoder::patch_cluster() const {
  return s_->parsed.model.segmentation.patch_cluster;
}
uint32_t ProgressiveDecoder::reference_vertex_count() const {
  return s_->parsed.model.header.reference_vertex_count;
}
double ProgressiveDecoder::open_seconds() const {
  return s_->open_seconds;
}

Result<FileSummary> summarize_mesh_file(std::span<const uint8_t> file, const std::string& name) {
  auto layout = read_layout(file, name);
  if (!layout) return layout.error();
  auto parsed = parse(*layout, DecodeOptions{}.max_faces, name, /*stencils=*/false);
  if (!parsed) return parsed.error();
  const Model* const model = &parsed->model;
  const SrHierarchy& h = model->base.hierarchy;
  FileSummary s;
  s.container_version = layout->view.version;
  s.file_bytes = layout->view.full_size;
  s.levels = h.levels();
  s.base_vertices = h.base_vertex_count();
  s.base_faces = static_cast<uint32_t>(h.base_triangles.size());
  s.vertices = h.total_vertex_count();
  s.faces = h.face_count.back();
  s.reference_vertex_count = model->header.reference_vertex_count;
  s.border = model->header.border;
  s.segmentation_level = model->header.segmentation_level;
  s.patch_count = model->segmentation.patch_count;
  s.clusters = model->segmentation.clusters;
  s.step = model->header.step;
  s.level_weights.assign(model->header.level_weights.begin(), model->header.level_weights.end());
  s.tangent_weight = model->header.tangent_weight;
  s.base_position_bits = model->header.base_position_bits;
  s.base_normal_bits = model->header.base_normal_bits;
  s.lifted = model->header.lifted;
  s.header_bytes = layout->header->length;
  s.base_bytes = layout->base->length;
  s.segmentation_bytes = layout->segmentation->length;
  for (const StreamLayout& l : parsed->streams) {
    StreamSummary sum;
    sum.stream = l.id;
    sum.entries = static_cast<uint32_t>(l.vertices.size());
    if (l.id < model->transform.patch_count) sum.cluster = model->segmentation.patch_cluster[l.id];
    s.streams.push_back(sum);
  }
  std::optional<DistortionTable> table;
  if (layout->distortion && layout->distortion->state == ChunkState::kComplete) {
    auto t =
        read_distortion_table(layout->distortion->bytes, s.streams.size(), layout->parts.size());
    if (!t) return make_error(t.error().code, name + ": " + t.error().message);
    table = std::move(t.value());
    for (size_t i = 0; i < s.streams.size(); ++i) {
      s.streams[i].initial_distortion = table->stream_initial[i];
      s.streams[i].distortion = table->stream_initial[i];
    }
  }
  for (size_t i = 0; i < layout->parts.size(); ++i) {
    const ChunkView* c = layout->parts[i];
    auto it = parsed->slot.find(c->stream);
    if (it == parsed->slot.end())
      return make_error(ErrorCode::kCorrupt,
                        fmt::format("{}: coefficient chunk of unknown stream {}", name, c->stream));
    StreamSummary& sum = s.streams[it->second];
    sum.coded_bytes += c->length;
    FileSummary::Part part{c->stream, c->part, c->offset, c->length, -1};
    if (table) part.distortion = sum.distortion = table->after_part[i];
    s.parts.push_back(part);
  }
  return s;
}

}  // namespace srwave
