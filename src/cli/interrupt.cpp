#include "interrupt.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <string>

#include "vbnoise/io/temporaries.hpp"

namespace vbnoise::cli {
namespace {

// Written by a handler on any thread, read by the progress callbacks on others.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "a signal handler writes it");
// Set by stop_at_once before it removes the temporaries: the process is ending by the signal.
std::atomic<int> g_stopping{0};

/// A second signal: the temporaries beside the outputs are removed, then the signal's default
/// action ends the process (raise() delivers it once this handler returns).
extern "C" void stop_at_once(int signal) {
  if (io::defer_signal_during_commit(signal)) return;  // raised again after the renames
  g_stopping = signal;
  io::remove_temporaries_now();
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

extern "C" void record_signal(int signal) {
  g_signal = signal;
  // Stages without progress reports (reading, the k-d tree) notice the signal only when they
  // end, so a second SIGINT or SIGTERM, of either kind, must stop the process at once
  // (signal() is async-signal-safe).
  std::signal(SIGINT, stop_at_once);
  std::signal(SIGTERM, stop_at_once);
}

std::string describe(int signal) {
  return signal == SIGINT ? "interrupted (SIGINT), nothing written"
                          : "terminated (SIGTERM), nothing written";
}

}  // namespace

Interrupted::Interrupted(int signal) : std::runtime_error(describe(signal)), signal_(signal) {}

namespace {

/// `handler` for SIGINT and SIGTERM, both blocked while it runs.
void install(void (*handler)(int), int flags) {
  struct sigaction action {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  action.sa_flags = flags;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace

void install_interrupt_handlers() {
  // Both blocked while it runs: a second signal waits until it has installed stop_at_once.
  // Reads and writes in progress go on and finish whole; record_signal resets both handlers.
  install(record_signal, SA_RESTART);
}

void install_stop_handlers() {
  install(stop_at_once, 0);
}

int received_signal() {
  return g_signal;
}

void throw_if_interrupted() {
  if (g_signal != 0) throw Interrupted(g_signal);
}

void wait_if_stopping() {
  if (g_stopping == 0) return;
  for (;;) pause();  // the handler's raise() ends the process
}

}  // namespace vbnoise::cli
