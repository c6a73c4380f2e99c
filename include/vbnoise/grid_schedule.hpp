// The local schedule of the diff method: fit centres from an octree over a fixed global grid,
// so that which points become centres depends only on the points near them. Unlike the
// paper's sequential sweeps (schedule.hpp), a tile of the cloud then schedules exactly the
// centres the whole cloud would (docs/method-notes.md, "The grid schedule").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>

#include "vbnoise/box.hpp"
#include "vbnoise/schedule.hpp"

namespace vbnoise {

/// Options of grid_schedule.
struct GridScheduleOptions {
  FitInputOptions input;    // how each centre's neighbourhood is chosen
  double cell = 0.0;        // side of the top cells (> 0), same units as the points
  double leaf_reach = 0.9;  // a cell is a leaf when all its points are members of its centre's
                            // fit within leaf_reach r of the centre (so each gets a bell weight
                            // of at least bell(leaf_reach r, merge_radius r) from it: 0.59 at
                            // diff's 2.83, 0.002 at 1; and more from the neighbouring cells'
                            // fits)
  int max_depth = 12;       // subdivisions of a top cell at most
};

/// The fits, in cell order (top cells by key, then their octants: spatial). Schedule::coverage
/// is left empty: the merge (tile_fits) adds the bells of the fits with their results.
/// `owned`: empty, or one flag per point; only the top cells of flagged points are scheduled
/// (a tile schedules its core's cells). `loaded`: the region whose points the index holds; a
/// neighbourhood (its sqrt(3) r ball) that leaves it may miss points, and is counted in
/// `Schedule::escaped` (then the tile needs a wider halo). The top cells are the cubes
/// [i, i + 1) x cell of the points' own coordinates (i integer); a cell that is not a leaf is
/// split into its eight octants, recursively. The centre of a cell is its point nearest the
/// cell's centre (ties by index). Threads never change the result.
Schedule grid_schedule(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                       const GridScheduleOptions& options, std::span<const std::uint8_t> owned,
                       const Box& loaded, const ScheduleProgress& progress, bool& cancelled,
                       int threads = 0);

/// Integer coordinates of a cube of a grid.
using CellKey = Eigen::Array<std::int64_t, 3, 1>;

/// Lexicographic order of keys (x, then y, then z), for ordered maps of cells and tiles.
struct CellKeyLess {
  bool operator()(const CellKey& a, const CellKey& b) const {
    for (int axis = 0; axis < 3; ++axis) {
      if (a[axis] != b[axis]) return a[axis] < b[axis];
    }
    return false;
  }
};

/// The top cell of a point: floor(p / cell) per axis.
CellKey top_cell(const Eigen::Vector3d& p, double cell);

}  // namespace vbnoise
