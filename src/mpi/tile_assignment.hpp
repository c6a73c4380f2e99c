// Which rank computes which tile: a static, deterministic balance of the tiles' point counts.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace vbnoise::mpi {

/// The rank of each tile, for tiles of `counts` core points given in key order: tiles by
/// decreasing count (ties by key order), each to the rank with the fewest points so far (ties
/// by lowest rank). The same on every rank for the same counts.
std::vector<int> assign_tiles(std::span<const std::uint64_t> counts, int ranks);

}  // namespace vbnoise::mpi
