// Embedded bit-plane coding of one coefficient stream (see include/srwave/codec.h and
// docs/codec.md).
#include "codec/bitplane_coder.h"

#include <bit>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "hierarchy/fresh_array.h"
#include "srwave/format.h"

namespace srwave::codec {

namespace {
// Component indices 3 i + c fit in 31 bits.
Status check_tree_size(const CoefficientTree& tree) {
  if (tree.size() >= (uint64_t{1} << 31) / 3)
    return make_error(ErrorCode::kLimit, "coefficient tree: too many entries");
  return Ok{};
}
}  // namespace

Result<Layout> make_layout(const CoefficientTree& tree) {
  if (tree.parent.size() != tree.level.size())
    return make_error(ErrorCode::kInvalidArgument,
                      "coefficient tree: parent and level sizes differ");
  SRWAVE_TRY(check_tree_size(tree));
  if (!tree.neighbours.empty()) {
    if (tree.neighbours.size() != kTreeNeighbours * tree.size())
      return make_error(ErrorCode::kInvalidArgument,
                        "coefficient tree: neighbour table of the wrong size");
    for (uint32_t q : tree.neighbours)
      if (q > tree.size())
        return make_error(ErrorCode::kInvalidArgument, "coefficient tree: neighbour out of range");
  }
  Layout layout;
  // Raw pointers and the open run in locals: a decoder calls this once per stream.
  const uint8_t* const levels = tree.level.data();
  const uint32_t* const parents = tree.parent.data();
  const uint32_t n = static_cast<uint32_t>(tree.size());
  uint32_t run_begin = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint8_t level = levels[i];
    if (level < 1 || level > kMaxLevels) [[unlikely]]
      return make_error(ErrorCode::kInvalidArgument,
                        "coefficient tree: level " + std::to_string(level) + " out of range");
    // The parent must come first so its state in the current pass is known to both sides
    // (kNoParent + 1 wraps to 0).
    static_assert(kNoParent + 1 == 0);
    if (parents[i] + 1 > i) [[unlikely]]
      return make_error(ErrorCode::kInvalidArgument, "coefficient tree: parent of entry " +
                                                         std::to_string(i) + " not before it");
    if (i > 0 && level != levels[i - 1]) {
      layout.runs.push_back({run_begin, i, levels[i - 1]});
      run_begin = i;
    }
    layout.max_level = std::max<int>(layout.max_level, level);
  }
  if (n > 0) layout.runs.push_back({run_begin, n, levels[n - 1]});
  layout.present.assign(layout.max_level + 1, false);
  for (const Run& r : layout.runs) layout.present[r.level] = true;
  return layout;
}

namespace {

// The neighbour table of a pass: the tree's with neighbour contexts, which it must then have.
Result<const uint32_t*> pass_neighbours(const CoefficientTree& tree, const QuantizerOptions& q) {
  if (!q.neighbour_contexts) return static_cast<const uint32_t*>(nullptr);
  if (tree.neighbours.size() != kTreeNeighbours * tree.size())
    return make_error(ErrorCode::kInvalidArgument,
                      "coefficient tree: neighbour contexts need its neighbour table");
  return tree.neighbours.data();
}

Status check_quantizer(const QuantizerOptions& q) {
  if (!(q.step > 0) || !std::isfinite(q.step))
    return make_error(ErrorCode::kInvalidArgument, "quantiser step must be positive and finite");
  if (!(q.rounding >= 0 && q.rounding <= 0.5))
    return make_error(ErrorCode::kInvalidArgument, "quantiser rounding must be in [0, 0.5]");
  return Ok{};
}

// Encoder side: the bits come from the quantised magnitudes; every state change updates the
// squared error of the pass (in units of q^2).
struct EncoderIo {
  ArithmeticEncoder coder;
  uint32_t* value = nullptr;  // quantised magnitudes, 3 per entry
  // The coefficients themselves (the caller's, 3 components per entry): signs and |x| / q come
  // from them when needed rather than from two more arrays of 3 per entry.
  const Vec3d* coefficients = nullptr;
  double step = 1;
  const PlaneState* state = nullptr;
  double rounding = 0;
  double reduction = 0;

  // The encoder never stops: checked and unchecked calls are the same.
  template <class Tag>
  bool code(BitModel& m, uint32_t idx, int plane, Tag) {
    const bool bit = (value[idx] >> plane) & 1;
    coder.encode(bit, m);
    return bit;
  }
  // Whether some component of `entry` has bit `plane` set: the entry decision's bit, and a
  // quiet group's entries'.
  bool significant_at(uint32_t entry, int plane) const {
    const uint32_t b = 3 * entry;
    return ((value[b] | value[b + 1] | value[b + 2]) >> plane) & 1;
  }
  template <class Tag>
  bool code_any(BitModel& m, uint32_t entry, int plane, Tag) {
    const bool bit = significant_at(entry, plane);
    coder.encode(bit, m);
    return bit;
  }
  template <class Tag>
  bool code_tangential(BitModel& m, uint32_t entry, int plane, Tag) {
    const uint32_t b = 3 * entry;
    const bool bit = ((value[b + 1] | value[b + 2]) >> plane) & 1;
    coder.encode(bit, m);
    return bit;
  }
  template <class Tag>
  bool code_group(BitModel& m, uint32_t first, int plane, Tag) {
    bool any = false;
    for (uint32_t k = 0; k < kGroupSize; ++k) any |= significant_at(first + k, plane);
    coder.encode(any, m);
    return any;
  }
  // The position of the group's first significant entry, its bits from the highest (the models'
  // binary tree: node 1, then 2 node + bit).
  template <class Tag>
  uint32_t code_group_position(BitModel* m, uint32_t first, int plane, Tag) {
    uint32_t k = 0;
    while (!significant_at(first + k, plane)) ++k;
    uint32_t node = 1;
    for (int b = kGroupPositionBits - 1; b >= 0; --b) {
      const bool bit = (k >> b) & 1;
      coder.encode(bit, m[node - 1]);
      node = 2 * node + bit;
    }
    return k;
  }
  template <class Tag>
  bool code_refinement(BitModel& m, uint32_t idx, int plane, Tag tag) {
    return code(m, idx, plane, tag);
  }
  template <class Tag>
  bool code_sign(BitModel& m, uint32_t idx, Tag) {
    const bool negative = component(idx) < 0;
    coder.encode(negative, m);
    return negative;
  }
  static constexpr uint64_t unchecked_entries() { return UINT64_MAX; }
  static constexpr bool stopped() { return false; }
  double component(uint32_t idx) const { return coefficients[idx / 3][static_cast<int>(idx % 3)]; }
  double scaled(uint32_t idx) const { return std::abs(component(idx)) / step; }
  void significant(uint32_t idx, int plane) {
    const double a = scaled(idx);
    const double e = a - reconstruct(int32_t{1} << plane, plane, rounding);
    reduction += a * a - e * e;
  }
  void refined(uint32_t idx, int plane, int32_t before) {
    const double a = scaled(idx);
    const double e0 = a - reconstruct(before, plane + 1, rounding);
    const double e1 = a - reconstruct(state->magnitude[idx], plane, rounding);
    reduction += e0 * e0 - e1 * e1;
  }
};

// The passes return at the first stopped(), so the decoder is always running when called. The
// range decoder's state is kept here as scalars, which a pass's local copy holds in registers;
// the decoder object gets it only for the general path near the end of the data (by value: the
// copy never escapes) and when the passes are done (sync).
struct DecoderIo {
  ArithmeticDecoder* coder;
  const uint8_t* data;
  uint64_t size;
  uint32_t range, value;  // the decoder's range and code
  uint64_t pos;
  bool stop = false;

  explicit DecoderIo(ArithmeticDecoder& c)
      : coder(&c),
        data(c.data().data()),
        size(c.data().size()),
        range(c.range()),
        value(c.code()),
        pos(c.bytes_read()),
        stop(c.stopped()) {}
  void sync() const { coder->set_state(range, value, pos); }

  [[gnu::always_inline]] bool bit(BitModel& m, Checked) {
    if (pos + 2 <= size) [[likely]]
      return ArithmeticDecoder::decode_fast(range, value, pos, data, m);
    const NearEnd r = near_end(*coder, range, value, pos, m);
    range = r.range;
    value = r.code;
    pos = r.pos;
    stop = r.stopped;
    return r.bit;
  }
  [[gnu::always_inline]] bool bit(BitModel& m, Unchecked) {
    return ArithmeticDecoder::decode_fast(range, value, pos, data, m);
  }
  // bit() for the decisions a predictor cannot guess and the pass uses as data: signs and
  // refinement bits (ArithmeticDecoder::decode_fast_unpredictable).
  [[gnu::always_inline]] bool unpredictable_bit(BitModel& m, Checked) {
    if (pos + 2 <= size) [[likely]]
      return ArithmeticDecoder::decode_fast_unpredictable(range, value, pos, data, m);
    return bit(m, Checked{});
  }
  [[gnu::always_inline]] bool unpredictable_bit(BitModel& m, Unchecked) {
    return ArithmeticDecoder::decode_fast_unpredictable(range, value, pos, data, m);
  }
  template <class Tag>
  [[gnu::always_inline]] bool code(BitModel& m, uint32_t, int, Tag tag) {
    return bit(m, tag);
  }
  template <class Tag>
  [[gnu::always_inline]] bool code_any(BitModel& m, uint32_t, int, Tag tag) {
    return bit(m, tag);
  }
  template <class Tag>
  [[gnu::always_inline]] bool code_tangential(BitModel& m, uint32_t, int, Tag tag) {
    return bit(m, tag);
  }
  template <class Tag>
  [[gnu::always_inline]] bool code_group(BitModel& m, uint32_t, int, Tag tag) {
    return bit(m, tag);
  }
  template <class Tag>
  [[gnu::always_inline]] uint32_t code_group_position(BitModel* m, uint32_t, int, Tag tag) {
    uint32_t node = 1;
    for (int b = 0; b < kGroupPositionBits; ++b) {
      node = 2 * node + bit(m[node - 1], tag);
      if constexpr (std::is_same_v<Tag, Checked>)
        if (stop) return 0;
    }
    return node - kGroupSize;
  }
  template <class Tag>
  [[gnu::always_inline]] bool code_sign(BitModel& m, uint32_t, Tag tag) {
    return unpredictable_bit(m, tag);
  }
  template <class Tag>
  [[gnu::always_inline]] bool code_refinement(BitModel& m, uint32_t, int, Tag tag) {
    return unpredictable_bit(m, tag);
  }
  // An entry takes at most 8 decisions (the entry's, the tangential pair's, a significance and
  // a sign decision per component) and a decision at most 2 bytes. A quiet group of 8 entries
  // takes at most 67 (its own 4, then at most 7 + 7 * 8 of its entries): 9 per entry covers
  // both. Entries whose bytes are all there, counted from here on, decode with decode_fast
  // and decode_fast_unpredictable alone (pos + 2 <= size before each decision).
  static constexpr uint64_t kEntryBytes = 9 * 2;
  uint64_t unchecked_entries() const { return pos < size ? (size - pos) / kEntryBytes : 0; }
  bool stopped() const { return stop; }
  void significant(uint32_t, int) {}
  void refined(uint32_t, int, int32_t) {}

 private:
  struct NearEnd {
    uint32_t range, code;
    uint64_t pos;
    bool bit, stopped;
  };
  [[gnu::noinline]] static NearEnd near_end(ArithmeticDecoder& coder, uint32_t range, uint32_t code,
                                            uint64_t pos, BitModel& m) {
    coder.set_state(range, code, pos);
    const bool bit = coder.decode_running(m);
    return {coder.range(), coder.code(), coder.bytes_read(), bit, coder.stopped()};
  }
};

// The header and the passes of a decoder; `state` is left as the passes leave it (untouched
// after a cut header, when `planes_decoded` is false).
struct PassesDecoded {
  StreamStatus status;
  bool planes_decoded = false;
  int stop_plane = -1;  // -1: complete
  bool stop_in_refinement = false;
  uint32_t stop = 0;  // component index of the cut
};

// The tree's layout: the caller's `known` one (its tree's size still checked), else one made
// into `made` (make_layout checks the tree).
Result<const Layout*> layout_of(const CoefficientTree& tree, const Layout* known,
                                std::optional<Result<Layout>>* made) {
  if (known) {
    SRWAVE_TRY(check_tree_size(tree));
    return known;
  }
  *made = make_layout(tree);
  if (!**made) return (*made)->error();
  return &(*made)->value();
}

// `known`: the tree's layout when the caller has it (else make_layout, which checks the tree).
Result<PassesDecoded> decode_passes(const CoefficientTree& tree, std::span<const uint8_t> bytes,
                                    const QuantizerOptions& quantizer, PlaneState& state,
                                    const Layout* known = nullptr) {
  SRWAVE_TRY(check_quantizer(quantizer));
  std::optional<Result<Layout>> made;
  auto resolved = layout_of(tree, known, &made);
  if (!resolved) return resolved.error();
  const Layout* const layout = *resolved;
  auto neighbours = pass_neighbours(tree, quantizer);
  if (!neighbours) return neighbours.error();

  PassesDecoded out;
  StreamStatus& st = out.status;
  ArithmeticDecoder coder(bytes);
  std::vector<uint8_t> level_planes(layout->max_level + 1, 0);
  int planes = 0;
  for (int j = 1; j <= layout->max_level && !coder.stopped(); ++j) {
    if (!layout->present[j]) continue;
    const uint32_t v = coder.decode_raw_bits(format::kBitplaneHeaderBits);
    if (coder.stopped()) break;
    if (v > format::kBitplaneMaxPlanes)
      return make_error(ErrorCode::kCorrupt, "coefficient stream: level " + std::to_string(j) +
                                                 " declares " + std::to_string(v) + " bit planes");
    level_planes[j] = static_cast<uint8_t>(v);
    planes = std::max<int>(planes, v);
  }
  st.bytes_read = std::min<uint64_t>(coder.bytes_read(), bytes.size());
  st.corrupt = coder.corrupt();
  if (coder.stopped()) return out;  // header cut: nothing known, all zero
  st.planes = planes;
  out.planes_decoded = true;

  state.reset(tree.size());
  auto contexts = std::make_unique<Contexts>();
  const PassContext x{tree,         *layout,
                      level_planes, state,
                      *contexts,    quantizer.version3_coding,
                      *neighbours,  quantizer.quiet_groups};
  DecoderIo io(coder);
  for (int p = planes - 1; p >= 0; --p) {
    if (!significance_pass(io, x, p, out.stop)) {
      out.stop_plane = p;
      break;
    }
    if (!refinement_pass(io, x, p, out.stop)) {
      out.stop_plane = p;
      out.stop_in_refinement = true;
      break;
    }
  }
  st.complete = out.stop_plane < 0;
  st.complete_planes = st.complete ? planes : planes - 1 - out.stop_plane;
  io.sync();
  st.corrupt = coder.corrupt();
  st.bytes_read = std::min<uint64_t>(coder.bytes_read(), bytes.size());
  return out;
}

// store(entry, component, value) with the reconstruction of every significant component
// (index 3 entry + component), in index order.
template <class Store>
void reconstruct_significant(const PassesDecoded& d, const PlaneState& state,
                             const QuantizerOptions& quantizer, Store&& store) {
  if (!d.planes_decoded) return;
  const uint8_t* const entry_plane = state.entry_plane;
  const uint8_t* const sig = state.significant_plane;
  const uint8_t* const negative = state.negative;
  const int32_t* const magnitude = state.magnitude;
  const uint32_t n = static_cast<uint32_t>(state.entries);
  // In locals: the stores may alias anything read through a reference.
  // A complete stream has stop_plane -1 (no component equals it) and no cut pass.
  const bool complete = d.status.complete, in_refinement = d.stop_in_refinement;
  const int stop_plane = d.stop_plane;
  const uint32_t stop = d.stop;
  const double rounding = quantizer.rounding, step = quantizer.step;
  // Lowest known plane: 0 when complete; else the cut plane for components the cut pass already
  // reached, one above for the others. reconstruct()'s half interval 0.5 * 2^known for each,
  // computed once (the same value, so the same sums).
  const double half_reached = complete ? 0.5 : 0.5 * static_cast<double>(int64_t{1} << stop_plane);
  const double half_above =
      complete ? 0.5 : 0.5 * static_cast<double>(int64_t{1} << (stop_plane + 1));
  for (uint32_t i = skip_insignificant(entry_plane, 0, n); i < n;
       i = skip_insignificant(entry_plane, i + 1, n)) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t idx = 3 * i + c;
      const uint8_t sp = sig[idx];
      if (sp == kInsignificant) continue;
      const bool reached = sp == stop_plane || (in_refinement && idx < stop);
      // reconstruct(magnitude, known, rounding): a significant magnitude is at least 1.
      const double r = (magnitude[idx] + (reached ? half_reached : half_above) - rounding) * step;
      // The sign by its bit, not a branch: signs are what no predictor guesses.
      const uint64_t sign = uint64_t{negative[idx]} << 63;
      store(i, c, std::bit_cast<double>(std::bit_cast<uint64_t>(r) ^ sign));
    }
  }
}

}  // namespace
}  // namespace srwave::codec

namespace srwave {

using namespace codec;

Result<EncodedCoefficients> encode_coefficients(const CoefficientTree& tree,
                                                std::span<const Vec3d> coefficients,
                                                const QuantizerOptions& quantizer) {
  StreamEncoder encoder;
  SRWAVE_TRY(encoder.start(tree, coefficients, quantizer));
  while (encoder.next_plane() >= 0) encoder.code_plane();
  return encoder.finish();
}

}  // namespace srwave

namespace srwave::codec {

struct StreamEncoder::State {
  Layout layout;
  const CoefficientTree* tree = nullptr;
  PlaneState plane_state;
  std::vector<uint32_t> own_value;  // io.value when the caller gives no room
  EncoderIo io;
  Contexts contexts;
  EncodedCoefficients out;
  double q2 = 0, left = 0;
  bool version3_coding = true;
  const uint32_t* neighbours = nullptr;  // pass_neighbours()
  bool quiet_groups = true;
  int next = -1;                 // plane of the next pass
  bool refinement_next = false;  // its significance pass is coded

  void record(int plane, PassKind pass) {
    left -= io.reduction;
    out.truncation_points.push_back(
        {plane, pass, io.coder.prefix_bytes_bound(), io.reduction * q2, std::max(left, 0.0) * q2});
    io.reduction = 0;
  }
};

StreamEncoder::StreamEncoder() = default;
StreamEncoder::~StreamEncoder() = default;
StreamEncoder::StreamEncoder(StreamEncoder&&) noexcept = default;
StreamEncoder& StreamEncoder::operator=(StreamEncoder&&) noexcept = default;

Status StreamEncoder::start(const CoefficientTree& tree, std::span<const Vec3d> coefficients,
                            const QuantizerOptions& quantizer, std::span<uint32_t> magnitudes,
                            const Layout* known) {
  SRWAVE_TRY(check_quantizer(quantizer));
  std::optional<Result<Layout>> made;
  auto resolved = layout_of(tree, known, &made);
  if (!resolved) return resolved.error();
  if (coefficients.size() != tree.size())
    return make_error(ErrorCode::kInvalidArgument, "coefficient count differs from the tree");
  auto neighbours = pass_neighbours(tree, quantizer);
  if (!neighbours) return neighbours.error();
  s_ = std::make_unique<State>();
  State& st = *s_;
  st.layout = made ? std::move(made->value()) : **resolved;
  st.tree = &tree;

  const size_t n = 3 * tree.size();
  PlaneState& state = st.plane_state;
  state.reset(tree.size());
  EncoderIo& io = st.io;
  if (magnitudes.size() >= n) {
    io.value = magnitudes.data();
  } else {
    srwave::detail::renew_fresh(st.own_value, n);
    st.own_value.resize(n);
    io.value = st.own_value.data();
  }
  io.coefficients = coefficients.data();
  io.step = quantizer.step;
  io.state = &state;
  io.rounding = quantizer.rounding;
  EncodedCoefficients& out = st.out;
  out.level_planes.assign(st.layout.max_level + 1, 0);
  const double limit = static_cast<double>(uint64_t{1} << format::kBitplaneMaxPlanes);
  double initial = 0;
  for (size_t i = 0; i < tree.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const double x = coefficients[i][c];
      if (!std::isfinite(x))
        return make_error(ErrorCode::kInvalidArgument,
                          "coefficient " + std::to_string(i) + " is not finite");
      const double a = std::abs(x) / quantizer.step;
      const double m = std::floor(a + quantizer.rounding);
      if (m >= limit)
        return make_error(ErrorCode::kLimit, "coefficient " + std::to_string(i) +
                                                 " needs more than 30 bit planes at this step");
      const size_t idx = 3 * i + c;
      io.value[idx] = static_cast<uint32_t>(m);
      initial += a * a;
      uint8_t& top = out.level_planes[tree.level[i]];
      top = std::max<uint8_t>(top, static_cast<uint8_t>(std::bit_width(io.value[idx])));
    }
  }
  st.q2 = quantizer.step * quantizer.step;
  st.version3_coding = quantizer.version3_coding;
  st.neighbours = *neighbours;
  st.quiet_groups = quantizer.quiet_groups;
  out.initial_distortion = initial * st.q2;
  for (int j = 1; j <= st.layout.max_level; ++j) {
    if (!st.layout.present[j]) continue;
    io.coder.encode_raw_bits(out.level_planes[j], format::kBitplaneHeaderBits);
    out.planes = std::max<int>(out.planes, out.level_planes[j]);
  }
  st.left = initial;
  st.record(out.planes, PassKind::kHeader);
  st.next = out.planes - 1;
  return Ok{};
}

int StreamEncoder::next_plane() const {
  return s_ ? s_->next : -1;
}

int StreamEncoder::next_pass() const {
  if (!s_ || s_->next < 0) return -1;
  return 2 * s_->next + (s_->refinement_next ? 0 : 1);
}

void StreamEncoder::code_pass() {
  if (!s_) return;
  State& st = *s_;
  const int p = st.next;
  if (p < 0) return;
  const PassContext x{*st.tree,    st.layout,          st.out.level_planes, st.plane_state,
                      st.contexts, st.version3_coding, st.neighbours,       st.quiet_groups};
  uint32_t stop = 0;  // the encoder never stops
  if (!st.refinement_next) {
    significance_pass(st.io, x, p, stop);
    st.record(p, PassKind::kSignificance);
    st.refinement_next = true;
    return;
  }
  refinement_pass(st.io, x, p, stop);
  st.record(p, PassKind::kRefinement);
  st.refinement_next = false;
  --st.next;
}

void StreamEncoder::code_plane() {
  const int p = next_plane();
  while (p >= 0 && next_plane() == p) code_pass();
}

uint64_t StreamEncoder::bytes_bound() const {
  return s_->io.coder.prefix_bytes_bound();
}

const EncodedCoefficients& StreamEncoder::coded() const {
  return s_->out;
}

// A stream stopped before its last pass starts like the whole one: its flush pins every
// pass coded so far whatever would follow, so each truncation point decodes as recorded.
EncodedCoefficients StreamEncoder::finish() {
  State& st = *s_;
  EncodedCoefficients out = std::move(st.out);
  out.bytes = st.io.coder.finish();
  for (TruncationPoint& t : out.truncation_points)
    t.bytes = std::min<uint64_t>(t.bytes, out.bytes.size());
  s_.reset();
  return out;
}

}  // namespace srwave::codec

namespace srwave {

Result<DecodedCoefficients> decode_coefficients(const CoefficientTree& tree,
                                                std::span<const uint8_t> bytes,
                                                const QuantizerOptions& quantizer) {
  PlaneState state;
  auto d = decode_passes(tree, bytes, quantizer, state);
  if (!d) return d.error();
  DecodedCoefficients out;
  out.coefficients.assign(tree.size(), Vec3d{});
  out.quantized.assign(3 * tree.size(), 0);  // zero where nothing is significant
  reconstruct_significant(*d, state, quantizer, [&](uint32_t i, int c, double value) {
    out.coefficients[i][c] = value;
    const int32_t m = state.magnitude[3 * i + c];
    out.quantized[3 * i + c] = value < 0 ? -m : m;
  });
  out.planes = d->status.planes;
  out.complete_planes = d->status.complete_planes;
  out.complete = d->status.complete;
  out.corrupt = d->status.corrupt;
  out.bytes_read = d->status.bytes_read;
  return out;
}

}  // namespace srwave

namespace srwave::codec {

Result<StreamStatus> decode_coefficients_into(const CoefficientTree& tree,
                                              std::span<const uint8_t> bytes,
                                              const QuantizerOptions& quantizer,
                                              std::span<const uint32_t> slot, std::span<Vec3d> out,
                                              PlaneState& state, const Layout* layout) {
  auto d = decode_passes(tree, bytes, quantizer, state, layout);
  if (!d) return d.error();
  const uint32_t* const target = slot.data();
  Vec3d* const values = out.data();
  reconstruct_significant(*d, state, quantizer,
                          [&](uint32_t i, int c, double value) { values[target[i]][c] = value; });
  return d->status;
}

}  // namespace srwave::codec
