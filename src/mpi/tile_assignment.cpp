#include "tile_assignment.hpp"

#include <algorithm>
#include <functional>
#include <numeric>
#include <queue>
#include <utility>

namespace vbnoise::mpi {

std::vector<int> assign_tiles(std::span<const std::uint64_t> counts, int ranks) {
  std::vector<std::size_t> order(counts.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return counts[a] > counts[b]; });
  // (load, rank), least loaded first, ties by lowest rank.
  using Load = std::pair<std::uint64_t, int>;
  std::priority_queue<Load, std::vector<Load>, std::greater<Load>> loads;
  for (int r = 0; r < ranks; ++r) loads.push({0, r});
  std::vector<int> owner(counts.size(), 0);
  for (std::size_t tile : order) {
    auto [load, r] = loads.top();
    loads.pop();
    owner[tile] = r;
    loads.push({load + counts[tile], r});
  }
  return owner;
}

}  // namespace vbnoise::mpi
