// Out of core: a binary PLY or LAS file estimated tile by tile through files in a temporary
// folder, so that memory follows the tile, not the cloud (docs/method-notes.md, "Tiles").
#pragma once

#include <cstdint>
#include <filesystem>

#include "vbnoise/estimate.hpp"
#include "vbnoise/io/point_stream.hpp"
#include "vbnoise/summary.hpp"
#include "vbnoise/tiling.hpp"

namespace vbnoise {

/// Options of estimate_out_of_core.
struct OutOfCoreOptions {
  std::filesystem::path temp_dir;    // a fresh folder is made in it for the tile files, and
                                     // removed at the end, failure or not (empty: the current
                                     // directory; the CLI gives the output's folder)
  std::size_t chunk = 1 << 16;       // points per read of the input and per write of the output
  io::StreamOutputOptions output{};  // quality flag (lattice follows the method)
};

/// What an out-of-core run produced besides the output file.
struct OutOfCoreRun {
  NoiseEstimate estimate;        // d, times, points without an estimate, normals given: no
                                 // per-point values (they are in the output) and no fits
  SummaryFigures summary;        // the summary's figures, from the tile files
  TilingReport tiling;           // the tiles
  std::uint64_t temp_bytes = 0;  // bytes written to the temporary folder
  double read_s = 0.0;           // the passes over the input (box, the tiles with points when
                                 // tiles are below the first halo, then binning)
  double write_s = 0.0;          // streaming the output, and the summary's passes
};

/// Bounding box and point count of a streamable input (the first pass).
struct StreamBox {
  Eigen::Vector3d lo, hi;
  std::uint64_t count = 0;
};
StreamBox stream_box(const io::PointStream& input, std::size_t chunk);

/// Estimates `input` and writes `output` (.ply or .las, the bytes `vbnoise estimate` writes):
/// pass 1 finds the box; pass 2 bins every point into the file of its tile and of the tiles
/// whose first halo holds it (when the tiles are smaller than the first halo, a read of the
/// positions before it finds the tiles with points, and only they get files); phase one runs per
/// tile (its halo doubled from the neighbours' files while a neighbourhood reaches past it),
/// writing the merge sums of its core and the fits it shares to the tiles they cover; phase two
/// adds those and writes sigma per point; the output is streamed in input order; the summary's
/// figures come from passes over the files. Memory follows the tile, not n. The same bits as
/// estimate_noise_tiled for the same tiling (and so, for diff and the peers, as estimate_noise).
/// Throws std::invalid_argument as estimate_noise does, io::IoError for files.
OutOfCoreRun estimate_out_of_core(const io::PointStream& input, const std::filesystem::path& output,
                                  const EstimateOptions& options, const TileOptions& tiles,
                                  const OutOfCoreOptions& files);

}  // namespace vbnoise
