// Tiles with halos over a cloud in memory: the layer above estimate_noise that the out-of-core
// and MPI drivers share (docs/method-notes.md, "Tiles").
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <string_view>

#include "vbnoise/estimate.hpp"
#include "vbnoise/tile_fits.hpp"

namespace vbnoise {

/// How a cloud is cut into tiles. No choice here changes the result of diff or the peers.
struct TileOptions {
  double tile_size = 0.0;               // side of a tile's core, input units; 0 = auto
  std::size_t auto_points = 2'000'000;  // auto: about this many points per tile
  double halo = 0.0;                    // first halo width, input units; 0 = 8 r (r guessed
                                        // from the box); doubled while a computation of the
                                        // core reaches past it
};

/// Sets tiles.tile_size from the text that the CLI's --tile-size and Python's tile_size take:
/// "auto" (0, the default), "none" (infinity: never tiled) or a positive finite length in input
/// units. Returns false, tiles unchanged, for any other text.
bool parse_tile_size(std::string_view text, TileOptions& tiles);

/// The same for a length: false, tiles unchanged, unless it is positive and finite.
bool set_tile_size(double size, TileOptions& tiles);

/// What a tiled run did.
struct TilingReport {
  std::size_t tiles = 0;         // tiles with at least one core point
  double tile_size = 0.0;        // side of a tile's core, input units (a whole number of cells)
  std::size_t widened = 0;       // halos doubled because a computation reached past them
  double widest_halo = 0.0;      // input units
  std::size_t largest_tile = 0;  // most points one tile held, core and halo
};

/// The tiles of a run: cores of a whole number of top cells, about options.tile_size wide
/// (auto: about options.auto_points per tile by the frame's density guess).
TileGrid tile_grid(const GlobalFrame& frame, const TileOptions& options, int k);

/// The halo a tile starts with.
double first_halo(const GlobalFrame& frame, const TileOptions& options);

/// estimate_noise, one tile at a time: each tile's core with a halo, phase one (tile_fits),
/// the exported fits handed to their tiles, phase two (add_imported, finish_tile). For diff and
/// the peers the result is estimate_noise's, bit for bit, for any tiling: the schedule is
/// local (grid_schedule), ties go by input index, the halo grows until no neighbourhood of the
/// core reaches past it, and the merge sums are exact. vb runs the paper's sweeps per tile, so
/// points near tile borders change (measured in docs/method-notes.md).
/// Throws what estimate_noise throws.
NoiseEstimate estimate_noise_tiled(std::span<const Eigen::Vector3d> positions,
                                   std::span<const Eigen::Vector3d> normals,
                                   const EstimateOptions& options, const TileOptions& tiles = {},
                                   TilingReport* report = nullptr);

}  // namespace vbnoise
