#include "vbnoise/thread_arena.hpp"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cstddef>
#include <mutex>

namespace vbnoise {
namespace {

/// Lets oneTBB run `threads` threads at once in the whole process, from now on. oneTBB applies
/// the least of the live max_allowed_parallelism controls, so one control per arena would cap
/// an arena of 40 threads at the 4 that a concurrent arena asked for (two Python threads):
/// there is one control for the process, raised as arenas ask for more, never lowered.
/// It is never destroyed: at exit oneTBB may already be gone.
void allow_threads(int threads) {
  if (threads <= tbb::info::default_concurrency()) return;
  static std::mutex mutex;
  static int allowed = 0;
  static tbb::global_control* control = nullptr;
  const std::lock_guard<std::mutex> lock(mutex);
  if (threads <= allowed) return;
  // The new one first: with both alive the old, smaller limit holds, never the default.
  auto* raised = new tbb::global_control(tbb::global_control::max_allowed_parallelism,
                                         static_cast<std::size_t>(threads));
  delete control;
  control = raised;
  allowed = threads;
}

}  // namespace

ThreadArena::ThreadArena(int threads) : arena_(threads > 0 ? threads : tbb::task_arena::automatic) {
  allow_threads(threads);
}

}  // namespace vbnoise
