// Adaptive binary arithmetic (range) coder: encoder and decoder side by side.
//
// Based on: G. N. N. Martin, "Range encoding: an algorithm for removing redundancy from a
// digitised message", 1979 (byte-wise renormalisation, carry propagation through a pending
// 0xFF run); J. Rissanen, G. Langdon, "Arithmetic coding", IBM J. Res. Dev. 1979.
//
// The coded value V lies in [0, 1); the encoder keeps the interval [low, low + range) scaled by
// 2^32 and emits a byte whenever range falls below 2^24. Probabilities are 16-bit estimates of a
// 0 bit, adapted by a shift whose size grows with the number of symbols seen (fast start, then a
// slow, precise estimate).
//
// The decoder is safe on untrusted input: bytes past the end are *unknown*. It keeps the lowest
// and the highest code value the missing bytes allow and stops (stopped() becomes true, every
// later bit is 0) at the first decision the known bytes do not determine, so every bit it
// returns before stopping is the bit the encoder coded. A code value outside the interval, which
// no encoder produces, sets corrupt(). Each call does a bounded amount of work.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "srwave/format.h"

namespace srwave::codec {

inline constexpr int kProbabilityBits = format::kArithmeticProbabilityBits;
inline constexpr uint32_t kProbabilityOne = 1u << kProbabilityBits;
inline constexpr uint32_t kHalf = kProbabilityOne / 2;
inline constexpr int kMaxAdaptShift = format::kArithmeticMaxAdaptShift;

// The adaptation shift after n symbols: 1, 2, 2, 3, 3, 3, 3, 4, ... (about 1 / (n + 1), like a
// count-based estimate) until kMaxAdaptShift.
constexpr int adapt_shift(uint32_t n) {
  const int s = 1 + (31 - __builtin_clz(n + 1));
  return s < kMaxAdaptShift ? s : kMaxAdaptShift;
}
// From this count on the shift is kMaxAdaptShift: counting stops there, and a table replaces
// the bit scan on every symbol.
inline constexpr uint16_t kAdaptSaturated = (1u << (kMaxAdaptShift - 1)) - 1;
static_assert(adapt_shift(kAdaptSaturated) == kMaxAdaptShift &&
              adapt_shift(kAdaptSaturated - 1) < kMaxAdaptShift);
inline constexpr auto kAdaptShift = [] {
  std::array<uint8_t, kAdaptSaturated + 1> t{};
  for (uint32_t n = 0; n <= kAdaptSaturated; ++n) t[n] = static_cast<uint8_t>(adapt_shift(n));
  return t;
}();

// An adaptive binary model: probability of a 0 in (0, 2^16), adapted by adapt_shift(symbols
// seen).
struct BitModel {
  uint16_t p0 = kHalf;
  uint16_t seen = 0;  // symbols coded, up to kAdaptSaturated

  // Both outcomes computed, then one picked by the bit (no branch on it, and a short chain from
  // the bit to the next use of the model). A saturated model (nearly all, after the first
  // symbols) shifts by the constant, an immediate operand; the count-based shift of a young
  // model (a shift by a register costs more micro-operations) has its own out-of-line path.
  void update(bool bit) {
    if (seen < kAdaptSaturated) [[unlikely]] {
      update_young(bit);
      return;
    }
    p0 = adapted(p0, bit, kMaxAdaptShift);
  }
  // update() for a bit no branch predictor guesses (a sign, a refinement bit): the outcome
  // picked by a mask, which the compiler cannot turn back into a branch.
  void update_unpredictable(bool bit) {
    if (seen < kAdaptSaturated) [[unlikely]] {
      update_young(bit);
      return;
    }
    const Outcomes o = outcomes(p0, kMaxAdaptShift);
    const uint32_t mask = 0u - static_cast<uint32_t>(bit);
    p0 = static_cast<uint16_t>((o.after_one & mask) | (o.after_zero & ~mask));
  }

 private:
  struct Outcomes {
    uint32_t after_zero, after_one;
  };
  static Outcomes outcomes(uint32_t p, int shift) {
    return {p + ((kProbabilityOne - p) >> shift), p - (p >> shift)};
  }
  static uint16_t adapted(uint32_t p, bool bit, int shift) {
    const Outcomes o = outcomes(p, shift);
    return static_cast<uint16_t>(bit ? o.after_one : o.after_zero);
  }
  [[gnu::noinline]] void update_young(bool bit) {
    p0 = adapted(p0, bit, kAdaptShift[seen]);
    ++seen;
  }
};

class ArithmeticEncoder {
 public:
  void encode(bool bit, BitModel& model) {
    encode_with(bit, model.p0);
    model.update(bit);
  }
  // An equiprobable bit (no model).
  void encode_raw(bool bit) { encode_with(bit, kHalf); }
  void encode_raw_bits(uint32_t value, int bits) {
    for (int i = bits - 1; i >= 0; --i) encode_raw((value >> i) & 1);
  }

  // Bytes a decoder needs to decode every bit coded so far, whatever follows (an upper bound:
  // everything emitted, pending and the 4 bytes of `low`).
  uint64_t prefix_bytes_bound() const { return out_.size() + has_cache_ + pending_ + 4; }
  // Ends the stream with the fewest bytes that pin the value inside the final interval for any
  // continuation, and returns the bytes.
  std::vector<uint8_t> finish();

 private:
  void encode_with(bool bit, uint32_t p0) {
    const uint32_t bound = (range_ >> kProbabilityBits) * p0;
    if (bit) {
      low_ += bound;
      range_ -= bound;
    } else {
      range_ = bound;
    }
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      shift_low();
    }
  }
  void shift_low();

  uint64_t low_ = 0;  // 32 bits plus a carry bit
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;  // last byte not yet final (a carry may still change it)
  bool has_cache_ = false;
  uint64_t pending_ = 0;  // 0xFF bytes after the cache, also waiting for a carry
  std::vector<uint8_t> out_;
};

class ArithmeticDecoder {
 public:
  explicit ArithmeticDecoder(std::span<const uint8_t> data);

  bool decode(BitModel& model) {
    const bool bit = decode_with(model.p0);
    if (!stopped_) model.update(bit);
    return bit;
  }
  bool decode_raw() { return decode_with(kHalf); }
  uint32_t decode_raw_bits(int bits) {
    uint32_t v = 0;
    for (int i = 0; i < bits; ++i) v = (v << 1) | decode_raw();
    return v;
  }
  // decode() for a caller that stops at the first stopped(): the same bits and model updates,
  // without the check for a decoder that has already stopped.
  bool decode_running(BitModel& model) {
    if (pos_ + 2 > data_.size()) [[unlikely]] {
      const bool bit = decode_near_end(model.p0);
      if (!stopped_) model.update(bit);
      return bit;
    }
    return decode_fast(range_, code_, pos_, data_.data(), model);
  }

  // decode_running while the next two bytes exist (pos + 2 <= size), on a caller's copy of the
  // state: separate scalars, which a decoding loop keeps in registers. Every byte read so far
  // was real: no slack, and the at most two renormalisation steps (both sub-ranges are at least
  // 256, as 1 <= p0 < 2^16) read without bounds checks. The same arithmetic as the general
  // path, which alone can stop: code < range holds before (checked when the first bytes are
  // read, kept by every step) and so after, as code - bound < range - bound, code < bound and
  // (code << 8) + 255 < range << 8.
  [[gnu::always_inline]] static bool decode_fast(uint32_t& range, uint32_t& code, uint64_t& pos,
                                                 const uint8_t* data, BitModel& model) {
    const bool bit = decode_fast_with(range, code, pos, data, model.p0);
    model.update(bit);
    return bit;
  }
  // decode_fast for a decision whose outcome no predictor guesses and that the caller uses as
  // data, not in a branch (a sign, a refinement bit): the interval and the model move by masks
  // instead of branches on the bit. The same arithmetic, so the same bits. bench_codec's
  // BM_DecodeBits: 7.1 -> 3.4 ns per decision at p = 1/2; at p = 0.05 the branches win (2.8
  // against 3.4 ns), so the skewed decisions keep them.
  [[gnu::always_inline]] static bool decode_fast_unpredictable(uint32_t& range, uint32_t& code,
                                                               uint64_t& pos, const uint8_t* data,
                                                               BitModel& model) {
    const uint32_t bound = (range >> kProbabilityBits) * model.p0;
    const bool bit = code >= bound;
    const uint32_t mask = 0u - static_cast<uint32_t>(bit);
    code -= bound & mask;
    range = ((range - bound) & mask) | (bound & ~mask);
    model.update_unpredictable(bit);
    renormalize(range, code, pos, data);
    return bit;
  }
  // decode_fast without a model (probability p0 of a 0).
  [[gnu::always_inline]] static bool decode_fast_with(uint32_t& range, uint32_t& code,
                                                      uint64_t& pos, const uint8_t* data,
                                                      uint32_t p0) {
    const uint32_t bound = (range >> kProbabilityBits) * p0;
    const bool bit = code >= bound;
    narrow(bit, bound, range, code);
    renormalize(range, code, pos, data);
    return bit;
  }
  // The state decode_fast works on, for a caller that hands it back and forth.
  uint32_t range() const { return range_; }
  uint32_t code() const { return code_; }
  std::span<const uint8_t> data() const { return data_; }
  void set_state(uint32_t range, uint32_t code, uint64_t pos) {
    range_ = range;
    code_ = code;
    pos_ = pos;
  }

  // A decision was not determined by the available bytes (or the stream is corrupt): the
  // decoder returns 0 from now on and the caller must discard the last bit.
  bool stopped() const { return stopped_; }
  // The code value left the interval: the bytes are not an encoder's output.
  bool corrupt() const { return corrupt_; }
  // Input bytes read into the code register so far (may exceed the data size near the end).
  uint64_t bytes_read() const { return pos_; }

 private:
  bool decode_with(uint32_t p0) {
    if (stopped_) return false;
    return decode_running_with(p0);
  }
  bool decode_running_with(uint32_t p0) {
    if (pos_ + 2 > data_.size()) [[unlikely]]
      return decode_near_end(p0);
    return decode_fast_with(range_, code_, pos_, data_.data(), p0);
  }
  // decode_fast's renormalisation: at most two bytes, both known to exist.
  [[gnu::always_inline]] static void renormalize(uint32_t& range, uint32_t& code, uint64_t& pos,
                                                 const uint8_t* data) {
    if (range < (1u << 24)) {
      range <<= 8;
      code = (code << 8) | data[pos++];
      if (range < (1u << 24)) {
        range <<= 8;
        code = (code << 8) | data[pos++];
      }
    }
  }
  // The sub-interval of `bit`: [bound, range) for 1, [0, bound) for 0.
  [[gnu::always_inline]] static void narrow(bool bit, uint32_t bound, uint32_t& range,
                                            uint32_t& code) {
    if (bit) {
      code -= bound;
      range -= bound;
    } else {
      range = bound;
    }
  }
  // The general path: some byte read so far or next may lie past the end.
  bool decode_near_end(uint32_t p0) {
    const uint32_t bound = (range_ >> kProbabilityBits) * p0;
    const bool bit = code_ >= bound;
    // With unknown bytes the code is anywhere in [code_, code_ + slack_]: both ends must agree.
    if (slack_ && (static_cast<uint64_t>(code_) + slack_ >= bound) != bit) {
      stopped_ = true;
      return false;
    }
    narrow(bit, bound, range_, code_);
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
    if (code_ >= range_) {
      corrupt_ = stopped_ = true;
      return false;
    }
    if (slack_ && slack_ > range_ - 1 - code_) slack_ = range_ - 1 - code_;
    return bit;
  }
  uint32_t next_byte() {
    const uint64_t p = pos_++;
    if (p < data_.size()) {
      slack_ <<= 8;
      return data_[p];
    }
    slack_ = (slack_ << 8) | 0xFF;  // the missing byte may be anything
    return 0;
  }

  std::span<const uint8_t> data_;
  uint64_t pos_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
  uint64_t slack_ = 0;  // code_ + slack_: the highest code value the missing bytes allow
  bool stopped_ = false, corrupt_ = false;
};

}  // namespace srwave::codec
