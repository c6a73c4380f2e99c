// estimate_noise_tiled (tiling.hpp) across the ranks of MPI_COMM_WORLD: each rank holds the
// points it read, the tiles are shared out by point count, points travel to the ranks of the
// tiles whose core or halo holds them, and fits and results travel back. Every number comes
// from tile_fits.hpp, as in memory, so the result is the in-memory tiled run's, bit for bit,
// for any number of ranks.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "vbnoise/estimate.hpp"
#include "vbnoise/tiling.hpp"

namespace vbnoise::mpi {

/// This rank's share of the input: points [begin, begin + positions.size()) in input order.
struct LocalPoints {
  std::uint64_t begin = 0;
  std::vector<Eigen::Vector3d> positions;  // as read
  std::vector<Eigen::Vector3d> normals;    // empty, or one per point (the same on every rank)
};

/// The first point of rank r's share when `count` points are split over `ranks` ranks:
/// r count / ranks, rounded down.
std::uint64_t share_begin(std::uint64_t count, int ranks, int r);

/// What the run gives this rank.
struct DistributedEstimate {
  std::vector<double> sigma;    // per point of this rank's share: as estimate_noise_tiled gives it
  std::vector<double> lattice;  // the same, vb only
  /// On rank 0 only: the run's mean_spacing, without_estimate and normals_given, as
  /// estimate_noise_tiled gives them; no per-point values and no fits. With one tile,
  /// estimate_noise's result but those (times included).
  NoiseEstimate whole;
  std::vector<FitRecord> fits;  // when asked: this rank's fit records (centre: global id), in
                                // no particular order; with one tile, all of them on rank 0
  std::size_t tiles = 0;        // tiles with at least one core point (every rank)
  std::size_t widened = 0;      // halo doublings over all tiles (every rank)
  double tile_size = 0.0;       // side of a tile's core, input units; 0 with one tile
};

/// The tiled estimate of the cloud whose shares the ranks hold: `count` points in all, with
/// bounding box [lo, hi] (lo != hi), input already checked (check_estimate_input). `fits`:
/// keep each rank's fit records (for the summary). A computation that throws on some rank fails
/// every rank (StepFailed). Collective.
DistributedEstimate estimate_distributed(const LocalPoints& local, std::uint64_t count,
                                         const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                         const EstimateOptions& options, const TileOptions& tiles,
                                         bool fits);

}  // namespace vbnoise::mpi
