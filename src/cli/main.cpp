// Entry point: parses the command line and runs the chosen sub-command.
#include <fmt/core.h>

#include <csignal>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "commands.hpp"
#include "interrupt.hpp"
#include "vbnoise/huge_pages.hpp"
#include "vbnoise/io/point_io.hpp"

namespace {

/// Runs a sub-command; any escaping error becomes one line on stderr and exit code 1.
int run_reporting_errors(const vbnoise::cli::Command& command) {
  try {
    return command.run();
  } catch (const vbnoise::cli::Interrupted& interrupted) {
    fmt::print(stderr, "vbnoise {}: {}\n", command.app->get_name(), interrupted.what());
    return interrupted.exit_code();
  } catch (const std::bad_alloc&) {
    vbnoise::cli::wait_if_stopping();
    fmt::print(stderr, "vbnoise {}: error: out of memory\n", command.app->get_name());
    return vbnoise::cli::kExitBadInput;
  } catch (const std::exception& error) {
    vbnoise::cli::wait_if_stopping();  // a write failed by a signal's removal of its temporary
    fmt::print(stderr, "vbnoise {}: error: {}\n", command.app->get_name(), error.what());
    return vbnoise::cli::kExitBadInput;
  }
}

}  // namespace

int main(int argc, char** argv) {
  vbnoise::restart_with_huge_pages(argv);
  // Past a file size limit (ulimit -f), write() then fails with EFBIG and the atomic writer
  // removes its temporary, instead of SIGXFSZ killing the process and leaving the temporary.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{
      "vbnoise: per-point noise of 3D point sets, by local differences (diff, the default) or "
      "the paper's variational Bayesian B-spline fits (vb)"};
  app.set_version_flag("--version", std::string("vbnoise ") + VBNOISE_VERSION);
  app.require_subcommand(1);
  const std::vector<vbnoise::cli::Command> commands = {
      vbnoise::cli::add_fit_command(app),      vbnoise::cli::add_estimate_command(app),
      vbnoise::cli::add_generate_command(app), vbnoise::cli::add_perturb_command(app),
      vbnoise::cli::add_compare_command(app),  vbnoise::cli::add_render_command(app),
  };
  // CLI11 says "A subcommand is required" of `vbnoise estmate`: name the word and the commands.
  std::string names;
  bool known = false;
  for (const vbnoise::cli::Command& command : commands) {
    names += (names.empty() ? "" : ", ") + command.app->get_name();
    known = known || (argc > 1 && command.app->get_name() == argv[1]);
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    fmt::print(stderr, "vbnoise: unknown command '{}' (commands: {}; see --help)\n", argv[1],
               names);
    return vbnoise::cli::kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    // --help and --version end here with code 0; every real parse error is a usage error.
    return app.exit(error) == 0 ? vbnoise::cli::kExitOk : vbnoise::cli::kExitUsage;
  }
  // A signal removes the temporaries beside the outputs and ends the run; estimate installs its
  // own handlers, which stop at its next progress report.
  vbnoise::cli::install_stop_handlers();
  for (const vbnoise::cli::Command& command : commands) {
    if (command.app->parsed()) return run_reporting_errors(command);
  }
  return vbnoise::cli::kExitUsage;
}
