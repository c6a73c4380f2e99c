// A sum of doubles without rounding, so that a summary comes out with the same bits however its
// terms were ordered or split between threads, tiles and ranks.
#pragma once

#include <array>
#include <cstdint>

namespace vbnoise {

/// The exact sum of doubles, held in fixed point over the whole double range: 2^-1074 (the
/// least subnormal) to beyond DBL_MAX, in 32-bit limbs, with counts of the infinite and NaN
/// terms beside. Adding is integer arithmetic, so the sum does not depend on the order of the
/// terms, and two sums add exactly. value() rounds it once, to nearest.
class ExactSum {
 public:
  static constexpr int kLimbs = 68;          // 2,176 bits: 2,098 of range, the rest for carries
  static constexpr int kWords = kLimbs + 3;  // the limbs, then the +inf, -inf and NaN counts
  using Words = std::array<std::int64_t, kWords>;

  /// Adds a term. An infinite or NaN term makes the sum what IEEE addition would make it:
  /// value() is then ±inf, or NaN (a NaN term, or infinities of both signs).
  void add(double term);
  /// Adds another sum.
  void add(const ExactSum& other);
  /// The sum rounded to the nearest double (even on a tie; ±inf beyond DBL_MAX).
  double value() const;

  /// The sum's words in canonical form: limb i counts units of 2^(32 i - 1074), every limb but
  /// the last in [0, 2^32), the last signed; then the special terms' counts. Words of sums from
  /// several processes may be added element-wise (up to 2^31 sums, as an MPI all-reduce does)
  /// and given back to from_words.
  Words words() const;
  static ExactSum from_words(const Words& words);

 private:
  void normalise();
  Words word_{};
  std::uint32_t pending_ = 0;  // additions since the carries were last propagated
};

}  // namespace vbnoise
