// Exact order statistics (medians, percentiles) of values spread over several parts (tile files,
// ranks) without gathering them: radix passes over each part, one byte of every value a pass.
// The result is the value that sorting all of them in one place would give, bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace vbnoise {

/// One wanted order statistic: the `rank`-th smallest (from 0) finite value of group `group`.
struct OrderTarget {
  std::uint32_t group = 0;  // which group of values (a point source ID's index, say)
  std::uint64_t rank = 0;   // 0: the least finite value of the group
};

/// Consecutive runs of a part's values with their groups (two spans of one length).
using GroupedChunk =
    std::function<void(std::span<const double> values, std::span<const std::uint32_t> groups)>;
/// Calls the chunk function over all of a part's values, in any order (non-finite values are
/// skipped, groups at or past `groups` too). Called once per pass, so it must give the same
/// values each time.
using GroupedValues = std::function<void(const GroupedChunk& chunk)>;

/// Adds `counts` element-wise over every part, in place, so that every part gets the totals
/// (an MPI all-reduce, say). Collective: every part calls it at the same point with the same
/// length. An empty function stands for a single part.
using SumOverParts = std::function<void(std::vector<std::int64_t>& counts)>;

/// The value of each target, or NaN where its group has `rank` or fewer finite values.
/// Eight passes over the values for each batch of 1,024 targets, each pass summing a histogram
/// of 256 counts per target over the parts. Zeros are read as +0.
std::vector<double> order_statistics(const GroupedValues& values, std::size_t groups,
                                     std::span<const OrderTarget> targets,
                                     const SumOverParts& sum = {});

}  // namespace vbnoise
