// SIGINT and SIGTERM during a long command: the handler only records the signal; the command
// notices it at its next progress report (estimate_noise's callback returns false), removes
// nothing it has not finished, and exits 128 + the signal number (130, 143). Outputs are written
// by rename: a signal arriving during a write lets the write end, and then nothing is renamed
// into place (estimate checks once more before it commits its outputs). A second
// signal removes the temporaries beside the outputs and an out-of-core run's tile folder
// (io::remove_temporaries_now) and gets the default action (immediate termination).
#pragma once

#include <stdexcept>

namespace vbnoise::cli {

/// Thrown by throw_if_interrupted(); main turns it into one line on stderr and exit_code().
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal);
  int exit_code() const { return 128 + signal_; }

 private:
  int signal_;
};

/// Routes SIGINT and SIGTERM to the recording handler for this process's lifetime.
void install_interrupt_handlers();

/// For the commands with no progress reports to stop at (generate, perturb, compare, render,
/// fit): SIGINT and SIGTERM remove the temporaries beside the outputs and end the process at once
/// by the signal's default action, as a second signal does. main installs them for every command;
/// estimate replaces them with install_interrupt_handlers().
void install_stop_handlers();

/// The signal received since install_interrupt_handlers(), or 0.
int received_signal();

/// Throws Interrupted when a signal has been received.
void throw_if_interrupted();

/// Waits, never returning, when a stop handler is ending the process on another thread: it
/// removes the temporaries beside the outputs, which can fail the write this thread is doing,
/// and the process must end by the signal (143), not report that failure and exit 1.
void wait_if_stopping();

}  // namespace vbnoise::cli
