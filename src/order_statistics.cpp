// Order statistics by radix passes (see order_statistics.hpp).
#include "vbnoise/order_statistics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace vbnoise {
namespace {

/// A key whose unsigned order is the order of the doubles (negatives flipped whole, positives
/// with the sign bit set), and its inverse.
std::uint64_t order_key(double value) {
  if (value == 0.0) value = 0.0;  // -0 and +0 are one value
  const auto bits = std::bit_cast<std::uint64_t>(value);
  return (bits >> 63) != 0 ? ~bits : bits | (std::uint64_t{1} << 63);
}

double from_order_key(std::uint64_t key) {
  const std::uint64_t bits = (key >> 63) != 0 ? key & ~(std::uint64_t{1} << 63) : ~key;
  return std::bit_cast<double>(bits);
}

/// A target being narrowed: the key bytes found so far and the rank among the keys that
/// start with them.
struct Search {
  std::uint64_t prefix = 0;
  std::uint64_t rank = 0;
  bool exists = true;
};

/// Targets per round of passes: their histograms take 2 MB.
constexpr std::size_t kBatch = 1024;

/// order_statistics for at most kBatch targets.
std::vector<double> batch_statistics(const GroupedValues& values, std::size_t groups,
                                     std::span<const OrderTarget> targets,
                                     const SumOverParts& sum) {
  std::vector<std::vector<std::size_t>> of_group(groups);
  std::vector<Search> search(targets.size());
  for (std::size_t t = 0; t < targets.size(); ++t) {
    if (targets[t].group < groups) of_group[targets[t].group].push_back(t);
    search[t].rank = targets[t].rank;
    search[t].exists = targets[t].group < groups;
  }
  std::vector<std::int64_t> histogram(256 * targets.size());
  for (int pass = 0; pass < 8; ++pass) {
    const int shift = 56 - 8 * pass;  // this pass's byte; the bytes above it are the prefix
    std::fill(histogram.begin(), histogram.end(), 0);
    values([&](std::span<const double> chunk, std::span<const std::uint32_t> group_of) {
      for (std::size_t i = 0; i < chunk.size(); ++i) {
        if (!std::isfinite(chunk[i]) || group_of[i] >= groups) continue;
        const std::uint64_t key = order_key(chunk[i]);
        const std::uint64_t prefix = pass == 0 ? 0 : key >> (shift + 8);
        for (std::size_t t : of_group[group_of[i]]) {
          if (search[t].prefix == prefix) ++histogram[256 * t + ((key >> shift) & 0xff)];
        }
      }
    });
    if (sum) sum(histogram);
    for (std::size_t t = 0; t < targets.size(); ++t) {
      std::uint64_t below = 0;
      int byte = 0;
      const std::int64_t* counts = histogram.data() + 256 * t;
      while (byte < 256 && below + static_cast<std::uint64_t>(counts[byte]) <= search[t].rank) {
        below += static_cast<std::uint64_t>(counts[byte++]);
      }
      if (byte == 256) {  // fewer keys than rank + 1 (known at the first pass)
        search[t].exists = false;
        byte = 0;
      }
      search[t].rank -= below;
      search[t].prefix = (search[t].prefix << 8) | static_cast<std::uint64_t>(byte);
    }
  }
  std::vector<double> result(targets.size());
  for (std::size_t t = 0; t < targets.size(); ++t) {
    result[t] = search[t].exists ? from_order_key(search[t].prefix)
                                 : std::numeric_limits<double>::quiet_NaN();
  }
  return result;
}

}  // namespace

std::vector<double> order_statistics(const GroupedValues& values, std::size_t groups,
                                     std::span<const OrderTarget> targets,
                                     const SumOverParts& sum) {
  std::vector<double> result;
  // Every part runs the same batches: the target count is the same on all of them.
  for (std::size_t begin = 0; begin < targets.size(); begin += kBatch) {
    const std::size_t count = std::min(kBatch, targets.size() - begin);
    const std::vector<double> batch =
        batch_statistics(values, groups, targets.subspan(begin, count), sum);
    result.insert(result.end(), batch.begin(), batch.end());
  }
  return result;
}

}  // namespace vbnoise
