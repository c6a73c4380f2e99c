// Exact summation in fixed point (see exact_sum.hpp).
#include "vbnoise/exact_sum.hpp"

#include <bit>
#include <cmath>
#include <limits>

namespace vbnoise {
namespace {

constexpr int kPositiveInfinities = ExactSum::kLimbs;
constexpr int kNegativeInfinities = ExactSum::kLimbs + 1;
constexpr int kNaNs = ExactSum::kLimbs + 2;
constexpr std::int64_t kMask = 0xffffffff;
// Each addition changes a limb by less than 2^32, so carries must run before 2^31 additions.
constexpr std::uint32_t kMaxPending = 1u << 29;

/// Propagates the carries: every limb but the last into [0, 2^32), the value unchanged.
void carry(ExactSum::Words& words) {
  for (int i = 0; i + 1 < ExactSum::kLimbs; ++i) {
    const std::int64_t up = words[i] >> 32;  // arithmetic shift: floor(limb / 2^32)
    words[i] -= up * (std::int64_t{1} << 32);
    words[i + 1] += up;
  }
}

/// The special value the sum takes, or 0 when all its terms were finite.
double special_value(const ExactSum::Words& words) {
  const bool positive = words[kPositiveInfinities] > 0, negative = words[kNegativeInfinities] > 0;
  if (words[kNaNs] > 0 || (positive && negative)) return std::numeric_limits<double>::quiet_NaN();
  if (positive) return std::numeric_limits<double>::infinity();
  if (negative) return -std::numeric_limits<double>::infinity();
  return 0.0;
}

/// The finite sum of canonical limbs, rounded to nearest.
double round_limbs(ExactSum::Words magnitude) {
  // A negative sum is negated in two's complement, limb by limb.
  const bool negative = magnitude[ExactSum::kLimbs - 1] < 0;
  if (negative) {
    std::int64_t borrow = 0;
    for (int i = 0; i < ExactSum::kLimbs; ++i) {
      std::int64_t v = -magnitude[i] - borrow;
      borrow = 0;
      if (i + 1 < ExactSum::kLimbs && v < 0) {
        v += std::int64_t{1} << 32;
        borrow = 1;
      }
      magnitude[i] = v;
    }
  }
  int top = ExactSum::kLimbs - 1;
  while (top >= 0 && magnitude[top] == 0) --top;
  if (top < 0) return 0.0;
  if (magnitude[top] >= (std::int64_t{1} << 32)) {  // only the last limb can be this wide
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  }
  // The top 64 bits of the magnitude in `head`, with a sticky bit for every bit below them, so
  // that one conversion to double rounds correctly (64 to 53 bits, the sticky bit below the
  // rounding point); `at` is the weight of head's lowest bit, in bits above 2^-1074. A sum
  // below 2^-1021 has at most 53 significant bits, so ldexp is exact there.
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

}  // namespace

void ExactSum::add(double term) {
  if (!std::isfinite(term)) {
    ++word_[std::isnan(term) ? kNaNs : term > 0 ? kPositiveInfinities : kNegativeInfinities];
    return;
  }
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
  for (int i = 0; i < 3; ++i) word_[limb + i] += negative ? -pieces[i] : pieces[i];
  if (++pending_ >= kMaxPending) normalise();
}

void ExactSum::add(const ExactSum& other) {
  normalise();
  const Words theirs = other.words();
  for (int i = 0; i < kWords; ++i) word_[i] += theirs[i];
  pending_ = 2;
}

void ExactSum::normalise() {
  if (pending_ == 0) return;
  carry(word_);
  pending_ = 0;
}

ExactSum::Words ExactSum::words() const {
  Words canonical = word_;
  if (pending_ > 0) carry(canonical);
  return canonical;
}

ExactSum ExactSum::from_words(const Words& words) {
  ExactSum sum;
  sum.word_ = words;
  sum.pending_ = 1;
  sum.normalise();
  return sum;
}

double ExactSum::value() const {
  const Words canonical = words();
  const double special = special_value(canonical);
  return special != 0.0 ? special : round_limbs(canonical);
}

}  // namespace vbnoise
