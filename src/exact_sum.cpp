// Exact summation in fixed point (see exact_sum.hpp).
#include "vbnoise/exact_sum.hpp"

#include <bit>
#include <cmath>
#include <limits>

namespace vbnoise {
namespace {

constexpr std::int64_t kMask = 0xffffffff;
// Each addition changes a limb by less than 2^33, so carries must run before 2^30 additions.
constexpr std::uint32_t kMaxPending = 1u << 29;

}  // namespace

void ExactSum::add(double term) {
  const auto bits = std::bit_cast<std::uint64_t>(term);
  const auto biased = static_cast<int>((bits >> 52) & 0x7ff);
  std::uint64_t mantissa = bits & ((std::uint64_t{1} << 52) - 1);
  if (biased != 0) mantissa |= std::uint64_t{1} << 52;
  if (mantissa == 0) return;
  // term = ±mantissa 2^(max(biased, 1) - 1075), that is mantissa at bit max(biased, 1) - 1.
  const int at = (biased == 0 ? 1 : biased) - 1;
  const int limb = at / 32, shift = at % 32;
  const std::uint64_t low = (mantissa << shift) & kMask;
  const std::uint64_t high = shift == 0 ? mantissa >> 32 : mantissa >> (32 - shift);
  const auto pieces = std::array<std::int64_t, 3>{static_cast<std::int64_t>(low),
                                                  static_cast<std::int64_t>(high & kMask),
                                                  static_cast<std::int64_t>(high >> 32)};
  const bool negative = (bits >> 63) != 0;
  for (int i = 0; i < 3; ++i) limb_[limb + i] += negative ? -pieces[i] : pieces[i];
  if (++pending_ >= kMaxPending) normalise();
}

void ExactSum::add(const ExactSum& other) {
  normalise();
  other.normalise();
  for (int i = 0; i < kLimbs; ++i) limb_[i] += other.limb_[i];
  pending_ = 2;
}

void ExactSum::normalise() const {
  if (pending_ == 0) return;
  for (int i = 0; i + 1 < kLimbs; ++i) {
    const std::int64_t carry = limb_[i] >> 32;  // arithmetic shift: floor(limb / 2^32)
    limb_[i] -= carry * (std::int64_t{1} << 32);
    limb_[i + 1] += carry;
  }
  pending_ = 0;
}

std::array<std::int64_t, ExactSum::kLimbs> ExactSum::limbs() const {
  normalise();
  return limb_;
}

ExactSum ExactSum::from_limbs(const std::array<std::int64_t, kLimbs>& limbs) {
  ExactSum sum;
  sum.limb_ = limbs;
  sum.pending_ = 1;
  sum.normalise();
  return sum;
}

double ExactSum::value() const {
  normalise();
  // The magnitude, in canonical limbs: a negative sum is negated in two's complement.
  std::array<std::int64_t, kLimbs> magnitude = limb_;
  const bool negative = magnitude[kLimbs - 1] < 0;
  if (negative) {
    std::int64_t borrow = 0;
    for (int i = 0; i < kLimbs; ++i) {
      std::int64_t v = -magnitude[i] - borrow;
      borrow = 0;
      if (i + 1 < kLimbs && v < 0) {
        v += std::int64_t{1} << 32;
        borrow = 1;
      }
      magnitude[i] = v;
    }
  }
  int top = kLimbs - 1;
  while (top >= 0 && magnitude[top] == 0) --top;
  if (top < 0) return 0.0;
  // The top 64 bits of the magnitude in `head`, with a sticky bit for every bit below them, so
  // that one conversion to double rounds correctly (64 to 53 bits, the sticky bit below the
  // rounding point); `at` is the weight of head's lowest bit, in bits above 2^-1074.
  if (magnitude[top] >= (std::int64_t{1} << 32)) {  // only the last limb can be this wide
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  }
  unsigned __int128 window = 0;
  int below = top;
  for (int taken = 0; taken < 3 && below >= 0; ++taken, --below) {
    window = (window << 32) | static_cast<std::uint64_t>(magnitude[below]);
  }
  int at = 32 * (below + 1);
  bool sticky = false;
  for (int i = below; i >= 0; --i) sticky = sticky || magnitude[i] != 0;
  const auto upper = static_cast<std::uint64_t>(window >> 64);
  const int width = upper != 0 ? 128 - std::countl_zero(upper)
                               : 64 - std::countl_zero(static_cast<std::uint64_t>(window));
  if (width > 64) {
    const int drop = width - 64;
    sticky = sticky || (window & ((static_cast<unsigned __int128>(1) << drop) - 1)) != 0;
    window >>= drop;
    at += drop;
  }
  auto head = static_cast<std::uint64_t>(window);
  if (sticky) head |= 1;
  const double result = std::ldexp(static_cast<double>(head), at - 1074);
  return negative ? -result : result;
}

}  // namespace vbnoise
