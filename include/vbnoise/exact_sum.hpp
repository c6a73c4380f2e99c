// A sum of doubles without rounding, so that a summary comes out with the same bits however its
// terms were ordered or split between threads, tiles and ranks.
#pragma once

#include <array>
#include <cstdint>

namespace vbnoise {

/// The exact sum of finite doubles, held in fixed point over the whole double range: 2^-1074
/// (the least subnormal) to beyond DBL_MAX, in 32-bit limbs. Adding is integer arithmetic, so
/// the sum does not depend on the order of the terms, and two sums add exactly. value() rounds
/// it once, to nearest (correctly wherever the result is a normal double).
class ExactSum {
 public:
  static constexpr int kLimbs = 68;  // 2,176 bits: 2,098 of range, the rest for carries

  /// Adds a finite term (a NaN or infinite one would be meaningless here: the caller skips it).
  void add(double term);
  /// Adds another sum.
  void add(const ExactSum& other);
  /// The sum rounded to the nearest double (even on a tie; ±inf beyond DBL_MAX; a subnormal
  /// result may be rounded twice).
  double value() const;

  /// The limbs in canonical form: limb i counts units of 2^(32 i - 1074), every limb but the
  /// last in [0, 2^32), the last signed. Limbs of sums from several processes may be added
  /// element-wise (up to 2^31 sums) and given back to from_limbs.
  std::array<std::int64_t, kLimbs> limbs() const;
  static ExactSum from_limbs(const std::array<std::int64_t, kLimbs>& limbs);

 private:
  void normalise() const;
  mutable std::array<std::int64_t, kLimbs> limb_{};
  mutable std::uint32_t pending_ = 0;  // additions since the carries were last propagated
};

}  // namespace vbnoise
