// vbnoise-mpi estimate: `vbnoise estimate` across the ranks of MPI_COMM_WORLD, for binary PLY
// and LAS inputs. The output is that of `vbnoise estimate` with the same options, byte for
// byte, for any number of ranks.
#pragma once

#include "estimate_args.hpp"

namespace vbnoise::mpi {

/// Runs the estimate; every rank calls it with the same arguments and gets the same exit code
/// (0, 1 for bad input or a failed output, 2 for a bad command line). Rank 0 prints the
/// summary and the usage errors; the first rank that fails prints why.
int run_mpi_estimate(const cli::EstimateArgs& args);

}  // namespace vbnoise::mpi
