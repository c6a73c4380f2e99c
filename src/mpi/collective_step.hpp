// Failing together: a step that may throw on some ranks only (a read, a write, a check), after
// which every rank knows whether all went well, so that no rank waits forever in the next
// collective for one that gave up.
#pragma once

#include <functional>
#include <string_view>

namespace vbnoise::mpi {

/// Thrown on every rank once a step failed on some rank (which has said why).
struct StepFailed {
  int exit_code = 1;
};

/// Runs `step` on this rank, then agrees with every rank on the outcome. When it threw on some
/// ranks, the lowest of them prints "vbnoise-mpi estimate: error: WHAT" on stderr, and every
/// rank throws StepFailed. Every rank must call it at the same point.
void collective_step(const std::function<void()>& step);

/// Prints "vbnoise-mpi estimate: error: MESSAGE" on stderr.
void print_error(std::string_view message);

}  // namespace vbnoise::mpi
