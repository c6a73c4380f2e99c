// The output file written by every rank at once: each rank's records at their fixed offsets
// (MPI-IO), into a temporary beside the output that rank 0 renames over it once all are written
// (io::OutputSet::stage and commit), so that a failure never leaves a half-written output.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

#include "vbnoise/io/point_stream.hpp"

namespace vbnoise::mpi {

/// Writes the bytes of `output` as `vbnoise estimate` writes it into the existing, empty file
/// `write_to` (rank 0's staged temporary, the same path on every rank): `layout` is
/// stream_output_layout of `input` (the same on every rank); this rank gives the records of
/// points [begin, begin + sigma.size()) with their `sigma` and `lattice` (empty unless the
/// layout has a lattice); rank 0 also writes the header and the trailer. Errors name `output`.
/// On failure on any rank every rank throws StepFailed (the failing rank says why). Collective.
void write_output(const std::filesystem::path& output, const std::filesystem::path& write_to,
                  const io::PointStream& input, const io::StreamOutputLayout& layout,
                  std::uint64_t begin, std::span<const double> sigma,
                  std::span<const double> lattice);

}  // namespace vbnoise::mpi
