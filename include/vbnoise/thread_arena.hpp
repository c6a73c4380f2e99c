// The threads of one run: an arena of exactly the threads asked for, even beyond the cores.
#pragma once

#include <tbb/task_arena.h>

#include <utility>

namespace vbnoise {

/// A tbb::task_arena of `threads` threads (0 or less: oneTBB's default, every core the process
/// may use).
///
/// Why not a plain task_arena: oneTBB caps its pool of workers at the cores, and an arena that
/// asks for more gets no more, with a warning on stderr ("The number of workers is currently
/// limited to 1", even under --quiet). So an arena of more threads than the cores raises that
/// cap for the process, with a tbb::global_control that stays (raised again by a larger arena,
/// never lowered; a smaller cap that the caller set stays in force, as oneTBB applies the least
/// of the active limits). Results never depend on the thread count, so oversubscribing the
/// cores changes no value, only the time. oneTBB's own ceiling on workers (256 or 4 per core,
/// fixed when its pool is first made) still holds.
class ThreadArena {
 public:
  explicit ThreadArena(int threads);
  tbb::task_arena& arena() { return arena_; }
  template <typename F>
  decltype(auto) execute(F&& f) {
    return arena_.execute(std::forward<F>(f));
  }

 private:
  tbb::task_arena arena_;
};

}  // namespace vbnoise
