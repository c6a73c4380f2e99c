#include "interrupt.hpp"

#include <signal.h>

#include <csignal>
#include <string>

namespace vbnoise::cli {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void record_signal(int signal) {
  g_signal = signal;
  // Stages without progress reports (reading, the k-d tree) notice the signal only when they
  // end, so a second SIGINT or SIGTERM, of either kind, must stop the process at once: both go
  // back to their default action (signal() is async-signal-safe).
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

std::string describe(int signal) {
  return signal == SIGINT ? "interrupted (SIGINT), nothing written"
                          : "terminated (SIGTERM), nothing written";
}

}  // namespace

Interrupted::Interrupted(int signal) : std::runtime_error(describe(signal)), signal_(signal) {}

void install_interrupt_handlers() {
  struct sigaction action {};
  action.sa_handler = record_signal;
  sigemptyset(&action.sa_mask);
  // Reads and writes in progress go on and finish whole; record_signal resets both handlers.
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int received_signal() {
  return g_signal;
}

void throw_if_interrupted() {
  if (g_signal != 0) throw Interrupted(g_signal);
}

}  // namespace vbnoise::cli
