// vbnoise-mpi: `vbnoise estimate` across the ranks of an MPI job, e.g.
//   mpirun -np 4 vbnoise-mpi estimate IN.las -o OUT.las --tile-size 50
// Every rank parses the same command line; rank 0 prints.
#include <fmt/core.h>
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>

#include "commands.hpp"
#include "estimate_args.hpp"
#include "exchange.hpp"
#include "mpi_estimate.hpp"
#include "vbnoise/io/temporaries.hpp"

namespace {

/// SIGINT and SIGTERM (mpirun sends SIGTERM to every rank on Ctrl-C or when a rank fails): the
/// temporaries beside the outputs are removed, then the default action ends the rank. A run
/// across ranks has no progress to stop at together, so it stops at once.
extern "C" void stop_at_once(int signal) {
  if (vbnoise::io::defer_signal_during_commit(signal)) return;  // raised again after it
  vbnoise::io::remove_temporaries_now();
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

int run(int argc, char** argv) {
  CLI::App app{
      "vbnoise-mpi: vbnoise estimate across the ranks of an MPI job (binary PLY or LAS "
      "input); the output is vbnoise estimate's, byte for byte"};
  app.set_version_flag("--version", std::string("vbnoise-mpi ") + VBNOISE_VERSION);
  app.require_subcommand(1);
  vbnoise::cli::EstimateArgs args;
  CLI::App* estimate =
      app.add_subcommand("estimate", "Estimate the noise sigma at every point, across the ranks");
  vbnoise::cli::add_estimate_options(*estimate, args);
  // The options vbnoise estimate has, as they stand across ranks (refused ones kept, so that
  // their refusal can say why).
  estimate->get_option("INPUT")->description(
      "Point cloud: binary .ply or .las, which every rank reads in ranges");
  for (const char* refused : {"--classes", "--fits", "--columns"}) {
    estimate->get_option(refused)->description(
        "Not supported across ranks (refused, exit 2; use vbnoise estimate)");
  }
  for (const char* unused : {"--progress", "--temp-dir"}) {
    estimate->get_option(unused)->description(
        "No effect across ranks (accepted, as vbnoise estimate takes it)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    // --help and --version end here with code 0; every real parse error is a usage error.
    const int code = vbnoise::mpi::rank() == 0 ? app.exit(error) : error.get_exit_code();
    return code == 0 ? vbnoise::cli::kExitOk : vbnoise::cli::kExitUsage;
  }
  return vbnoise::mpi::run_mpi_estimate(args);
}

}  // namespace

int main(int argc, char** argv) {
  // Past a file size limit, write() fails with EFBIG instead of SIGXFSZ killing the rank.
  std::signal(SIGXFSZ, SIG_IGN);
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  std::signal(SIGINT, stop_at_once);  // after MPI_Init, which could set handlers of its own
  std::signal(SIGTERM, stop_at_once);
  int code = vbnoise::cli::kExitBadInput;
  try {
    code = run(argc, argv);
  } catch (const std::exception& error) {
    // Outside the steps that fail together (e.g. out of memory in an exchange): the other ranks
    // may be waiting in a collective, so the whole job ends here.
    fmt::print(stderr, "vbnoise-mpi estimate: error: {}\n", error.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, vbnoise::cli::kExitBadInput);
  }
  MPI_Finalize();
  return code;
}
