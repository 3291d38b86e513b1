// Internals of the bit-plane coder shared by the encoder and the decoder: contexts, per-entry
// state and the two passes, written once as templates over the bit source (encoder or decoder)
// so both sides see the same contexts in the same order.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "codec/arithmetic_coder.h"
#include "hierarchy/fresh_array.h"
#include "srwave/codec.h"

namespace srwave::codec {

inline constexpr uint8_t kInsignificant = 0xFF;
inline constexpr int kParentStates = 4;  // none, insignificant, significant recently, long ago
inline constexpr int kLevelBuckets = 4;  // finest level, finest - 1, finest - 2, coarser
inline constexpr int kPlaneBuckets = 3;  // first plane of the level, second, later
inline constexpr int kOtherStates = 3;   // 0, 1, 2 other components of the entry significant
// Version 4: neighbours with something significant (0, 1, 2 or more), and the vote of the
// neighbours' normal signs (none or tied, positive, negative) for the sign of the normal.
inline constexpr int kNeighbourStates = 3;
inline constexpr int kNeighbourSignStates = 3;
// Entries per quiet group (version 5): groups start at every kGroupSize-th entry of a run. 8
// against 4: fewer instructions and mispredicted branches in the decoder (bench file 1.745 G ->
// 1.704 G and 19.5 M -> 17.4 M), the same bytes within 0.01 dB; 16 gained nothing more.
inline constexpr uint32_t kGroupSize = 8;
inline constexpr int kGroupPositionBits = 3;
inline constexpr int kGroupSizeModels = kGroupSize - 1;
static_assert(kGroupSize == 1u << kGroupPositionBits && kGroupSize % 8 == 0);

struct Contexts {
  BitModel vertex[kNeighbourStates * kParentStates * kLevelBuckets * kPlaneBuckets];
  // "The tangent or the bitangent becomes significant" (version 3): parent's tangential state
  // (the more significant of its two) x normal significant (no, yes) x level x plane bucket.
  BitModel tangential[kParentStates * 2 * kLevelBuckets * kPlaneBuckets];
  BitModel significance[3 * kParentStates * kOtherStates * kLevelBuckets * kPlaneBuckets];
  BitModel sign[3 * 3 * kNeighbourSignStates];
  BitModel refinement[3 * 2];
  // Version 5: "some entry of the quiet group becomes significant", per level x plane bucket,
  // and the position of the first that does (its bits from the highest, each with the model
  // of the bits above it: a binary tree of kGroupSize - 1 models).
  BitModel group[kLevelBuckets * kPlaneBuckets];
  BitModel group_position[kGroupSizeModels];
};

// Entries of one level stored consecutively: a pass skips whole runs above their top plane.
struct Run {
  uint32_t begin, end;
  uint8_t level;
};

struct Layout {
  std::vector<Run> runs;
  int max_level = 0;
  std::vector<bool> present;  // per level 0..max_level
};
Result<Layout> make_layout(const CoefficientTree& tree);

// Significance plane of a parent that does not exist: the guard bytes just before the arrays,
// read at index parent + 1 (kNoParent + 1 wraps to 0), so a pass looks up a parent's state
// without a branch on kNoParent. Above every real plane, distinct from kInsignificant.
inline constexpr uint8_t kNoParentPlane = 0xFE;

// What both sides know of every component (3 per entry), in one block of fresh memory.
// Magnitudes and signs are read only where a component is significant, which writes them
// first: reset() leaves them as they are.
struct PlaneState {
  int32_t* magnitude = nullptr;  // bits known so far (< 2^30; the decoder's output in place)
  uint8_t* significant_plane = nullptr;  // 3 guard bytes before it (kNoParentPlane)
  uint8_t* negative = nullptr;
  // Per entry: the plane at which its first component became significant (the highest of its
  // components' planes), kInsignificant before. One byte tells a pass what it needs of an
  // entry that has nothing significant, and of the parent's state for the entry decision.
  uint8_t* entry_plane = nullptr;  // 1 guard byte before it (kNoParentPlane)
  // Version 4, kept up to date by the entries that become significant (each pushes to its
  // neighbours once, where a decision reading its neighbours would read them at every plane):
  // per entry two bytes, how many neighbours have something significant and (int8_t) the sum
  // of their normals' signs (+1 positive, -1 negative). One guard entry before it, which empty
  // neighbour slots (index 0) write to and no decision reads.
  uint8_t* neighbourhood = nullptr;
  size_t entries = 0;

  explicit PlaneState(size_t n = 0) { reset(n); }
  // Room for n entries without a new block (a decoder of many streams sizes it once).
  void reserve(size_t n) {
    if (n <= capacity_ && block_.data()) return;  // (the guards need a block even for 0)
    block_ = srwave::detail::FreshArray<int32_t>((kEntryBytes * n + kGuardBytes + 3) / 4);
    capacity_ = n;
  }
  // The state before any pass.
  void reset(size_t n) {
    reserve(n);
    entries = n;
    magnitude = block_.data();
    significant_plane = reinterpret_cast<uint8_t*>(magnitude + 3 * capacity_) + 3;
    negative = significant_plane + 3 * capacity_;
    entry_plane = negative + 3 * capacity_ + 1;
    neighbourhood = entry_plane + capacity_ + 2;
    std::fill_n(significant_plane - 3, 3, kNoParentPlane);
    entry_plane[-1] = kNoParentPlane;
    std::fill_n(significant_plane, 3 * n, kInsignificant);
    std::fill_n(entry_plane, n, kInsignificant);
    std::fill_n(neighbourhood - 2, 2 * n + 2, uint8_t{0});
  }

 private:
  static constexpr size_t kEntryBytes = 3 * sizeof(int32_t) + 3 + 3 + 1 + 2;
  static constexpr size_t kGuardBytes = 3 + 1 + 2;
  srwave::detail::FreshArray<int32_t> block_;
  size_t capacity_ = 0;
};

struct PassContext {
  const CoefficientTree& tree;
  const Layout& layout;
  const std::vector<uint8_t>& level_planes;  // per level
  PlaneState& state;
  Contexts& contexts;
  bool tangential_pairs = true;  // QuantizerOptions::version3_coding
  // tree.neighbours with QuantizerOptions::neighbour_contexts, else null.
  const uint32_t* neighbours = nullptr;
  bool quiet_groups = false;  // QuantizerOptions::quiet_groups
};

// Parent state from the parent's significance plane sp (of one component, or of the entry
// for the maximum over its components): insignificant / significant at p or p + 1 / higher.
inline int parent_state(uint8_t sp, int plane) {
  if (sp == kInsignificant) return 1;
  return sp <= plane + 1 ? 2 : 3;
}

// The significance plane of the more significant of a parent's tangent and bitangent (the
// guards' kNoParentPlane when there is no parent).
inline uint8_t tangential_plane(uint8_t tangent, uint8_t bitangent) {
  if (tangent == kInsignificant) return bitangent;
  if (bitangent == kInsignificant) return tangent;
  return std::max(tangent, bitangent);
}

// Version 4's neighbour states: significant neighbours 0, 1, 2 or more; the vote of the
// neighbours' normal signs, 0 none or tied, 1 more positive, 2 more negative.
inline int neighbour_state(uint8_t significant_neighbours) {
  return std::min<int>(significant_neighbours, kNeighbourStates - 1);
}
inline int neighbour_sign_state(uint8_t vote_byte) {
  const auto vote = static_cast<int8_t>(vote_byte);
  return (vote > 0) + 2 * (vote < 0);
}

// The first entry in [i, end) with something significant (entry_plane not kInsignificant),
// reading eight entries at a time: most entries have nothing significant in the first planes.
inline uint32_t skip_insignificant(const uint8_t* entry_plane, uint32_t i, uint32_t end) {
  static_assert(kInsignificant == 0xFF);
  if constexpr (std::endian::native == std::endian::little) {
    for (; i + 8 <= end; i += 8) {
      uint64_t w;
      std::memcpy(&w, entry_plane + i, 8);
      if (w != ~uint64_t{0}) return i + std::countr_one(w) / 8;
    }
  }
  while (i < end && entry_plane[i] == kInsignificant) ++i;
  return i;
}

// The first entry in [i, end) that a refinement pass of `plane` codes bits of: something
// significant above the plane (entry_plane in (plane, kInsignificant)). Sixteen entries at a
// time with SSE2: entries that became significant in this plane's own pass sit among the others,
// and a branch per entry on them would mispredict.
inline uint32_t skip_unrefined(const uint8_t* entry_plane, uint32_t i, uint32_t end, int plane) {
  static_assert(kInsignificant == 0xFF);
  const auto first = static_cast<uint8_t>(plane + 1);
#if defined(__SSE2__)
  // ep - first (mod 256) <= kInsignificant - 1 - first, unsigned: min(x, limit) == x.
  const __m128i offset = _mm_set1_epi8(static_cast<char>(first));
  const __m128i limit = _mm_set1_epi8(static_cast<char>(kInsignificant - 1 - first));
  for (; i + 16 <= end; i += 16) {
    const __m128i x =
        _mm_sub_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(entry_plane + i)), offset);
    const int found = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_min_epu8(x, limit), x));
    if (found) return i + static_cast<uint32_t>(std::countr_zero(static_cast<unsigned>(found)));
  }
#endif
  while (i < end && (entry_plane[i] < first || entry_plane[i] == kInsignificant)) ++i;
  return i;
}

// Whether the kGroupSize entries from g form a quiet group: nothing significant in them, in
// their parents (or no parent) and in their neighbours. Word reads for the first two (most
// groups that are not quiet have a significant entry), the parents last. (Evaluating all of it
// before one branch trades as many cycles in instructions as it saves in mispredictions.)
inline bool quiet_group(const uint8_t* entry_plane, const uint8_t* neighbourhood,
                        const uint8_t* parent_entry_plane, const uint32_t* parents, uint32_t g) {
  static_assert(kInsignificant == 0xFF);
  if constexpr (std::endian::native == std::endian::little) {
    for (uint32_t w = 0; w < kGroupSize; w += 8) {
      uint64_t planes;
      std::memcpy(&planes, entry_plane + g + w, 8);
      if (planes != ~uint64_t{0}) return false;
    }
    for (uint32_t w = 0; w < 2 * kGroupSize; w += 8) {
      uint64_t counts;  // (count, vote) byte pairs: the counts are the low bytes
      std::memcpy(&counts, neighbourhood + 2 * size_t{g} + w, 8);
      if (counts & 0x00FF00FF00FF00FFull) return false;
    }
  } else {
    for (uint32_t k = 0; k < kGroupSize; ++k)
      if (entry_plane[g + k] != kInsignificant || neighbourhood[2 * (g + k)] != 0) return false;
  }
  for (uint32_t k = 0; k < kGroupSize; ++k)
    if (parent_entry_plane[parents[g + k] + 1] < kNoParentPlane) return false;
  return true;
}

// Entry i has become significant (first: its first component) or its normal has, with this
// sign vote (int8_t -1 or +1 mod 256, 0 for another component): what its neighbours count.
// Out of line: the pass's hot path keeps its registers.
[[gnu::noinline]] inline void push_to_neighbours(const PassContext& x, uint32_t i, uint8_t first,
                                                 uint8_t vote) {
  const uint32_t* q = x.neighbours + kTreeNeighbours * size_t{i};
  uint8_t* const push = x.state.neighbourhood - 2;  // indexed by 2 (neighbour + 1)
  if constexpr (std::endian::native == std::endian::little) {
    // Both bytes of a neighbour in one 16-bit add: a real entry's count (low byte) stays at
    // most kTreeNeighbours (each neighbour pushes `first` once), so it never carries into the
    // vote, which wraps mod 256 as a byte would. The guard entry's count may carry, into its own
    // vote, which nothing reads.
    static_assert(kTreeNeighbours < 255);
    const auto pair = static_cast<uint16_t>(first | (vote << 8));
    for (int k = 0; k < kTreeNeighbours; ++k) {
      uint16_t w;
      std::memcpy(&w, push + 2 * size_t{q[k]}, 2);
      w = static_cast<uint16_t>(w + pair);
      std::memcpy(push + 2 * size_t{q[k]}, &w, 2);
    }
  } else {
    for (int k = 0; k < kTreeNeighbours; ++k) {
      push[2 * q[k]] += first;
      push[2 * q[k] + 1] += vote;
    }
  }
}

// A pass works on a local copy of the bit source (moved in and back): a local whose address
// never escapes can live in registers, while the original behind a reference would be
// reloaded after every byte store of the pass.
template <class Io>
struct LocalIo {
  Io& owner;
  Io io;
  explicit LocalIo(Io& o) : owner(o), io(std::move(o)) {}
  // Inlined on every path, the unwinding one too: an out-of-line call would take the local's
  // address, and a local whose address is taken lives in memory (measured: the decoder's
  // range and code were stored and reloaded around every decision).
  [[gnu::always_inline]] ~LocalIo() { owner = std::move(io); }
  LocalIo(const LocalIo&) = delete;
  LocalIo& operator=(const LocalIo&) = delete;
};

// Checked / unchecked decisions: a pass hands one of these tags to every Io call. Unchecked:
// the bit source cannot stop there (the decoder has the bytes of every decision of the entries
// it allowed, Io::unchecked_entries), so the pass neither asks stopped() nor the decoder tests
// for the end of its data.
using Checked = std::true_type;
using Unchecked = std::false_type;

// Significance pass of `plane`. Io provides code(model, index, plane, tag), code_any(model,
// entry, plane, tag), code_sign(model, index, tag) (a bit no predictor guesses), stopped(),
// significant(index, plane) and unchecked_entries() (how many entries from here on may be coded
// unchecked). Returns false with `stop` = the component index where the bit source stopped.
template <class Io>
[[gnu::always_inline]] inline bool significance_pass(Io& source, const PassContext& x, int plane,
                                                     uint32_t& stop) {
  LocalIo<Io> local(source);
  Io& io = local.io;
  // Raw pointers in locals: the uint8_t stores below may alias anything, vectors' internals
  // included, so reading through the vectors would reload them after every store.
  uint8_t* const sig = x.state.significant_plane;
  uint8_t* const neg = x.state.negative;
  uint8_t* const entry_plane = x.state.entry_plane;
  int32_t* const magnitude = x.state.magnitude;
  const uint32_t* const parents = x.tree.parent.data();
  // Indexed by neighbour + 1 (0 for an empty slot: the guards).
  const uint32_t* const neighbours = x.neighbours;
  const uint8_t* const neighbourhood = x.state.neighbourhood;
  // Indexed by parent + 1 (0 for kNoParent: the guards, kNoParentPlane).
  const uint8_t* const parent_entry_plane = entry_plane - 1;
  const uint8_t* const parent_sig = sig - 3;
  const uint8_t* const parent_neg = neg - 3;
  Contexts& ctx = x.contexts;
  const int max_level = x.layout.max_level;
  const bool pairs = x.tangential_pairs;
  // Per significance plane of a parent, for this plane: the offset of its parent_state()'s
  // models (state 0 for no parent), entry decision (per count of significant neighbours, at most
  // kTreeNeighbours, too) and component c's: a load instead of compares and index arithmetic.
  constexpr int kBuckets = kLevelBuckets * kPlaneBuckets;  // models per (state, ...) context
  uint16_t entry_offset_of[kTreeNeighbours + 1][256], tangential_offset_of[256],
      component_offset_of[3][256];
  for (int sp = 0; sp < 256; ++sp) {
    const int ps = sp == kNoParentPlane ? 0 : parent_state(static_cast<uint8_t>(sp), plane);
    for (int n = 0; n <= kTreeNeighbours; ++n)
      entry_offset_of[n][sp] = static_cast<uint16_t>(
          (neighbour_state(static_cast<uint8_t>(n)) * kParentStates + ps) * kBuckets);
    tangential_offset_of[sp] = static_cast<uint16_t>(ps * 2 * kBuckets);
    for (int c = 0; c < 3; ++c)
      component_offset_of[c][sp] =
          static_cast<uint16_t>((c * kParentStates + ps) * kOtherStates * kBuckets);
  }
  for (const Run& run : x.layout.runs) {
    const int top = x.level_planes[run.level];
    if (plane >= top) continue;
    const int lb = std::min(max_level - run.level, kLevelBuckets - 1);
    const int pb = std::min(top - 1 - plane, kPlaneBuckets - 1);
    BitModel* const vertex_models = ctx.vertex + lb * kPlaneBuckets + pb;
    BitModel* const significance_models = ctx.significance + lb * kPlaneBuckets + pb;
    BitModel* const tangential_models = ctx.tangential + lb * kPlaneBuckets + pb;
    BitModel& group_model = ctx.group[lb * kPlaneBuckets + pb];
    // Entry i; false when the bit source stopped. `known_any`: a quiet group's decisions said
    // that i has something significant at this plane (no entry decision). Inlined by force: the
    // compiler's own choice (a call per entry) cost 30 % more instructions.
    auto entry = [&](auto checked, uint32_t i, bool known_any) __attribute__((always_inline))
                     ->bool {
      constexpr bool kChecked = decltype(checked)::value;
      const uint32_t base = 3 * i;
      const uint32_t p = parents[i] + 1;
      uint8_t* sp = sig + base;
      int count = 0;
      bool implied = false;
      if (known_any) {
        implied = true;
      } else if (entry_plane[i] == kInsignificant) {
        // One decision for the usual case: the whole entry stays insignificant. Context: the
        // parent's state, the maximum over its components, and (version 4) the neighbours'.
        BitModel& m = vertex_models[entry_offset_of[neighbourhood[2 * i]][parent_entry_plane[p]]];
        const bool any = io.code_any(m, i, plane, checked);
        if (kChecked && io.stopped()) return stop = base, false;
        if (!any) return true;
        implied = true;  // some component becomes significant: the last one if no other did
      } else {
        count = (sp[0] != kInsignificant) + (sp[1] != kInsignificant) + (sp[2] != kInsignificant);
        if (count == 3) return true;
      }
      // pair_pending: the tangential pair's decision said yes and the tangent has not become
      // significant, so the bitangent is implied.
      bool pair_pending = false;
      for (int c = 0; c < 3; ++c) {
        if (sp[c] != kInsignificant) continue;
        const uint8_t parent_sp = parent_sig[3 * p + c];
        if (pairs && c == 1 && sp[2] == kInsignificant) {
          // Tangent and bitangent both insignificant: one decision for the pair first (with the
          // tangent weight they often stay so for several planes after the normal). Implied
          // when the entry's decision said yes and the normal said no.
          if (!(implied && count == 0)) {
            const uint8_t pair_sp = tangential_plane(parent_sp, parent_sig[3 * p + 2]);
            BitModel& m = tangential_models[tangential_offset_of[pair_sp] +
                                            (sp[0] != kInsignificant) * kBuckets];
            const bool pair = io.code_tangential(m, i, plane, checked);
            if (kChecked && io.stopped()) return stop = base + c, false;
            if (!pair) break;
            pair_pending = true;
          }
        }
        bool bit = true;
        if (!(c == 2 && ((implied && count == 0) || pair_pending))) {
          const int others = std::min(count, kOtherStates - 1);
          BitModel& m = significance_models[component_offset_of[c][parent_sp] + others * kBuckets];
          bit = io.code(m, base + c, plane, checked);
          if (kChecked && io.stopped()) return stop = base + c, false;
        }
        if (!bit) continue;
        pair_pending = false;
        // Sign context: the parent's sign where the parent's component is significant, and
        // (version 4, the normal only) the vote of the neighbours' normal signs.
        const int parent_sign = parent_sp < kNoParentPlane ? 1 + parent_neg[3 * p + c] : 0;
        const int neighbour_sign = c == 0 ? neighbour_sign_state(neighbourhood[2 * i + 1]) : 0;
        BitModel& sign_model =
            ctx.sign[(c * 3 + parent_sign) * kNeighbourSignStates + neighbour_sign];
        const bool negative = io.code_sign(sign_model, base + c, checked);
        if (kChecked && io.stopped()) return stop = base + c, false;
        sp[c] = static_cast<uint8_t>(plane);
        if (neighbours && (count == 0 || c == 0))
          push_to_neighbours(x, i, count == 0, c != 0 ? 0 : negative ? 0xFF : 1);
        if (count == 0) entry_plane[i] = static_cast<uint8_t>(plane);
        neg[base + c] = negative;
        magnitude[base + c] = int32_t{1} << plane;
        io.significant(base + c, plane);
        ++count;
      }
      return true;
    };
    // The kGroupSize entries from g (a group start, all in the run): one decision when the
    // group is quiet (nothing significant in it, at its parents or its neighbours), else entry
    // by entry. False when the bit source stopped.
    auto group = [&](auto checked, uint32_t g) __attribute__((always_inline))->bool {
      constexpr bool kChecked = decltype(checked)::value;
      if (quiet_group(entry_plane, neighbourhood, parent_entry_plane, parents, g)) {
        const bool any = io.code_group(group_model, g, plane, checked);
        if (kChecked && io.stopped()) return stop = 3 * g, false;
        if (!any) return true;
        const uint32_t first = io.code_group_position(ctx.group_position, g, plane, checked);
        if (kChecked && io.stopped()) return stop = 3 * g, false;
        if (!entry(checked, g + first, true)) return false;
        for (uint32_t k = first + 1; k < kGroupSize; ++k)
          if (!entry(checked, g + k, false)) return false;
        return true;
      }
      // The usual path: a group that is not quiet, entry by entry.
      for (uint32_t k = 0; k < kGroupSize; ++k)
        if (!entry(checked, g + k, false)) return false;
      return true;
    };
    // Blocks of entries the bit source allows unchecked, one checked entry (or group) between
    // them (only near the end of a decoder's data). With quiet groups the run goes group by
    // group, its last run.size() % kGroupSize entries alone.
    const uint32_t grouped_end =
        x.quiet_groups ? run.end - (run.end - run.begin) % kGroupSize : run.begin;
    for (uint32_t i = run.begin; i < run.end;) {
      const uint32_t unchecked_end =
          i + static_cast<uint32_t>(std::min<uint64_t>(io.unchecked_entries(), run.end - i));
      for (; i + kGroupSize <= unchecked_end && i < grouped_end; i += kGroupSize)
        group(Unchecked{}, i);
      for (; i < unchecked_end && i >= grouped_end; ++i) entry(Unchecked{}, i, false);
      if (i == run.end) break;
      if (i < grouped_end) {
        if (!group(Checked{}, i)) return false;
        i += kGroupSize;
      } else {
        if (!entry(Checked{}, i, false)) return false;
        ++i;
      }
    }
  }
  return true;
}

// Refinement pass of `plane`: one bit of every component significant at a higher plane, by
// Io::code_refinement (as code(), for bits no predictor guesses). Io::refined(index, plane)
// sees each update.
template <class Io>
[[gnu::always_inline]] inline bool refinement_pass(Io& source, const PassContext& x, int plane,
                                                   uint32_t& stop) {
  LocalIo<Io> local(source);
  Io& io = local.io;
  const uint8_t* const sig = x.state.significant_plane;
  const uint8_t* const entry_plane = x.state.entry_plane;
  int32_t* const magnitude = x.state.magnitude;
  Contexts& ctx = x.contexts;
  // Entry i; false when the bit source stopped.
  auto refine = [&](auto checked, uint32_t i) __attribute__((always_inline))->bool {
    constexpr bool kChecked = decltype(checked)::value;
    // Nothing significant above this plane (its first component's plane).
    if (entry_plane[i] <= plane) return true;
    const uint32_t idx = 3 * i;
    for (int c = 0; c < 3; ++c) {
      const uint8_t sp = sig[idx + c];
      if (sp == kInsignificant || sp <= plane) continue;
      BitModel& m = ctx.refinement[c * 2 + (sp == plane + 1)];
      const bool bit = io.code_refinement(m, idx + c, plane, checked);
      if (kChecked && io.stopped()) return stop = idx + c, false;
      const int32_t before = magnitude[idx + c];
      magnitude[idx + c] = before | (int32_t{bit} << plane);
      io.refined(idx + c, plane, before);
    }
    return true;
  };
  for (const Run& run : x.layout.runs) {
    if (plane + 1 >= x.level_planes[run.level]) continue;  // nothing significant above yet
    for (uint32_t i = run.begin; i < run.end;) {
      const uint32_t unchecked_end =
          i + static_cast<uint32_t>(std::min<uint64_t>(io.unchecked_entries(), run.end - i));
      for (i = skip_unrefined(entry_plane, i, unchecked_end, plane); i < unchecked_end;
           i = skip_unrefined(entry_plane, i + 1, unchecked_end, plane))
        refine(Unchecked{}, i);
      if (i == run.end) break;
      if (!refine(Checked{}, i)) return false;
      ++i;
    }
  }
  return true;
}

// Reconstruction of a component whose bits above `known` (its lowest known plane) are known:
// the midpoint of the interval of |x| / q those bits leave, [m - r, m + 2^known - r).
inline double reconstruct(int32_t magnitude, int known, double rounding) {
  if (magnitude == 0) return 0;
  // 2^known from a signed integer: one conversion instruction (unsigned 64-bit takes several).
  return magnitude + 0.5 * static_cast<double>(int64_t{1} << known) - rounding;
}

// What decoding a stream tells besides the coefficients (as in DecodedCoefficients).
struct StreamStatus {
  int planes = 0, complete_planes = 0;
  bool complete = false, corrupt = false;
  uint64_t bytes_read = 0;
};

// decode_coefficients for a caller that gathers many streams in one array: the reconstruction
// of entry k's significant components goes to out[slot[k]]; nothing else is written (so the
// other components keep the zeros the caller put there). `state` is scratch, reused between
// calls to spare allocations. `layout`: make_layout(tree) when the caller has it (a tree it
// built itself, trusted: not checked again), else computed.
Result<StreamStatus> decode_coefficients_into(const CoefficientTree& tree,
                                              std::span<const uint8_t> bytes,
                                              const QuantizerOptions& quantizer,
                                              std::span<const uint32_t> slot, std::span<Vec3d> out,
                                              PlaneState& state, const Layout* layout = nullptr);

// The encoder of one stream (encode_coefficients), pass by pass: a caller that needs only a
// prefix (a file budget) stops coding where no allocation can reach.
class StreamEncoder {
 public:
  StreamEncoder();
  ~StreamEncoder();
  StreamEncoder(StreamEncoder&&) noexcept;
  StreamEncoder& operator=(StreamEncoder&&) noexcept;

  // Quantises and codes the header; `tree` and `coefficients` must outlive the encoder, and so
  // must `magnitudes` if given: room for the quantised magnitudes (3 per entry), so that a
  // caller of many streams keeps them in one array (else the encoder allocates its own).
  // `layout`: make_layout(tree) when the caller has it (trusted), else computed.
  Status start(const CoefficientTree& tree, std::span<const Vec3d> coefficients,
               const QuantizerOptions& quantizer, std::span<uint32_t> magnitudes = {},
               const Layout* layout = nullptr);
  int next_plane() const;  // plane of the next pass; -1: every plane coded
  // The next pass, as an order key: 2 plane + 1 for a significance pass, 2 plane for a
  // refinement pass (passes come in decreasing key order); -1: every plane coded.
  int next_pass() const;
  void code_pass();                          // the next pass alone
  void code_plane();                         // the passes left of next_plane()
  uint64_t bytes_bound() const;              // a prefix that decodes everything coded so far
  const EncodedCoefficients& coded() const;  // truncation points so far (bytes: bounds)
  EncodedCoefficients finish();              // flushes the coder

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace srwave::codec
