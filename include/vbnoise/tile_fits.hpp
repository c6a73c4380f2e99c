// One tile of a tiled run: its fits, the fits it shares with the tiles around it, and the
// merge of its core points. The drivers (tiling.hpp in memory, out_of_core.hpp from files,
// vbnoise-mpi across machines) only move points and fits; every number comes from here, so
// that every driver gives the same bits (docs/method-notes.md, "Tiles").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "vbnoise/estimate.hpp"
#include "vbnoise/grid_schedule.hpp"

namespace vbnoise {

/// A 128-bit integer for exact fixed-point sums (a GCC and Clang extension: __extension__ keeps
/// a consumer's -Wpedantic quiet).
__extension__ typedef __int128 Int128;

/// What every tile of one run agrees on: fixed by the bounding box and the point count alone.
struct GlobalFrame {
  Eigen::Vector3d middle = Eigen::Vector3d::Zero();  // box centre, subtracted from positions
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();  // box sides, input units
  Eigen::Vector3d low = Eigen::Vector3d::Zero();     // box's low corner, recentred
  std::uint64_t count = 0;                           // points in the whole cloud
  double cell = 0.0;    // top-cell side of the grid schedule, input units
  double radius = 0.0;  // r expected from the box and count (a k-nearest radius), input units
  double unit = 0.0;    // fixed-point unit of the exact sum of nearest-neighbour distances
};

/// The frame of a cloud with bounding box [lo, hi] and `count` points, fits of k neighbours.
/// r is guessed from the box's surface, (2/3)(xy + yz + zx), as if the points covered that
/// area evenly (a line's length when it is flat); the top cell is r. A poor guess costs
/// time (more or deeper cells), never exactness: each cell adapts to its own r.
GlobalFrame global_frame(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::uint64_t count,
                         int k);

/// A tile's points, core and halo, by increasing global id (input order), recentred.
struct TilePoints {
  std::vector<std::uint64_t> ids;          // global ids (input order), increasing
  std::vector<Eigen::Vector3d> positions;  // input position - frame.middle
  std::vector<Eigen::Vector3d> normals;    // empty, or one per point
  std::vector<std::uint8_t> core;          // 1 for the tile's own points, 0 for its halo
  Box loaded;  // recentred region of which every point of the cloud is here
};

/// A fit as another tile sees it: where it is, what it found, and which of that tile's points
/// it covers.
struct SharedFit {
  std::uint64_t centre_id = 0;                       // global id of the centre
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // recentred centre position
  double radius = 0.0;                               // r, input units
  double sigma = 0.0;                                // the fit's sigma (NaN unless ok)
  double m = 0.0;                                    // lattice side (vb), else 0
  FitStatus status = FitStatus::ok;                  // the fit's outcome
  std::vector<std::uint64_t> members;                // global ids of members, increasing
};

/// Exact sum of nearest-neighbour distances, in units of GlobalFrame::unit: the same
/// whatever order the tiles add it in.
struct SpacingSum {
  Int128 units = 0;         // sum of round(distance / unit)
  std::uint64_t count = 0;  // distances summed
  void add(const SpacingSum& other) {
    units += other.units;
    count += other.count;
  }
  double mean(double unit) const { return count ? double(units) * unit / double(count) : 0.0; }
};

/// The merge sums of one point (Eq. 27-29), in fixed point so that they are exact: fits may
/// be added in any order, by any tile or rank, and give the same bits.
struct MergeSums {
  Int128 sigma = 0;     // sum of phi sigma_fit, units of GlobalFrame::unit
  Int128 weight = 0;    // sum of phi over the fits that gave an estimate, units of 2^-62
  Int128 lattice = 0;   // sum of phi m (vb), units of 2^-56
  Int128 coverage = 0;  // sum of phi over every fit (L of Eq. 28), units of 2^-62
  /// The terms one fit with bell weight phi at the point adds.
  static MergeSums of(double phi, FitStatus status, double sigma_fit, double m, double unit);
  /// Adds another point's or fit's sums: integer additions, exact in any order.
  void add(const MergeSums& terms);
  /// Adds a fit's bell weight phi at the point: add(of(...)).
  void add(double phi, FitStatus status, double sigma_fit, double m, double unit);
};

/// Phase one of a tile: everything computed from its own points.
struct TileFits {
  std::vector<FitInput> inputs;     // fits centred in the core, by increasing centre id
  std::vector<FitRecord> records;   // their outcomes (centre: tile index)
  std::vector<MergeSums> sums;      // per tile point: the own fits' sums (core points only)
  std::vector<double> peer_sigma;   // peers: sigma of every core point (NaN for halo points)
  std::vector<double> home_radius;  // diff: per tile point, r of its home fit (0: none known)
  SpacingSum spacing;               // nearest-neighbour distances of the core points
  std::size_t escaped = 0;          // computations that reached past `loaded`: widen the halo
  bool normals_given = false;       // the frames used the input's normals
  bool cancelled = false;           // the progress callback stopped the run
};

/// Runs the VB fits (vb) of `inputs` on `points` in parallel, in batches so that progress ("fits")
/// and cancel are reported from the calling thread; records[j] is inputs[j]'s outcome. Returns
/// false when cancelled.
bool run_fits(std::span<const Eigen::Vector3d> points, std::span<const FitInput> inputs,
              const EstimateOptions& options, std::vector<FitRecord>& records);

/// Runs phase one on a tile: the schedule of its core's cells (diff; vb: the paper's sweeps
/// over its core points, which tile borders change), their fits, or the peers of its core.
TileFits tile_fits(const TilePoints& tile, const GlobalFrame& frame,
                   const EstimateOptions& options);

/// The tiles: cubes of cells_per_tile^3 top cells, so that a top cell lies in one tile.
struct TileGrid {
  double cell = 0.0;                 // top-cell side (GlobalFrame::cell), input units
  std::int64_t cells_per_tile = 1;   // tile side in top cells
  CellKey origin = CellKey::Zero();  // the top cell of the box's low corner: tiles start there
  /// The tile whose core holds a recentred point.
  CellKey tile_of(const Eigen::Vector3d& p) const;
  /// The core of a tile, recentred; halo h widens it by h on every side.
  Box core(const CellKey& tile, double halo = 0.0) const;
};

/// A fit destined for one tile.
struct ExportedFit {
  CellKey tile;   // the tile whose core holds the members
  SharedFit fit;  // members: those in that tile only
};

/// The fits of `fits` that cover points outside the tile's core, one ExportedFit per fit and
/// destination tile: what the other tiles need.
std::vector<ExportedFit> exported_fits(const TilePoints& tile, const TileFits& fits,
                                       const TileGrid& grid);

/// diff: the factor on the merge bell of a fit of radius `radius` (input units) at a member
/// whose home fit has radius `home_radius`: 1 up to twice the home fit's radius, then
/// (2 home_radius / radius)^2. A fit centred on an outlier off the surface reaches far for its k
/// neighbours; its bell would spread over the square of that reach. 1 when home_radius is 0.
double wide_fit_factor(double radius, double home_radius);

/// The weight phi of a fit of radius `radius` at a member `distance` from its centre (input
/// units): for vb the paper's bell of support r (Eq. 27); for diff a bell of support
/// DiffOptions::merge_radius r, times wide_fit_factor(radius, home_radius).
double merge_weight(const EstimateOptions& options, double distance, double radius,
                    double home_radius);

/// Adds fits of other tiles to the sums of the tile's core points (members outside the core
/// are ignored), weighted by merge_weight with `home_radius` (per tile point, as
/// TileFits::home_radius). Any order: the sums are exact.
void add_imported(const TilePoints& tile, const GlobalFrame& frame,
                  std::span<const SharedFit> imported, std::span<const double> home_radius,
                  const EstimateOptions& options, std::vector<MergeSums>& sums);

/// Per core point of a tile, in id order.
struct TileResult {
  std::vector<std::uint64_t> ids;  // global ids of the core points, increasing
  std::vector<double> sigma;       // NaN where no fit gave an estimate
  std::vector<double> lattice;     // vb only
  std::vector<double> coverage;    // L of Eq. 28 (diff, vb)
  std::size_t without_estimate = 0;
};

/// Phase two: the per-point values of the tile's core from its sums (own fits and imported),
/// or the peers' sigma.
TileResult finish_tile(const TilePoints& tile, const GlobalFrame& frame, const TileFits& fits,
                       const EstimateOptions& options);

}  // namespace vbnoise
