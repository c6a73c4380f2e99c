#include "vbnoise/thread_arena.hpp"

#include <tbb/info.h>

#include <cstddef>

namespace vbnoise {
namespace {

/// The global_control that lets an arena of `threads` threads have them all; none when the
/// default pool already does.
std::unique_ptr<tbb::global_control> allowance_for(int threads) {
  if (threads <= tbb::info::default_concurrency()) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(threads));
}

}  // namespace

ThreadArena::ThreadArena(int threads)
    : allowance_(allowance_for(threads)),
      arena_(threads > 0 ? threads : tbb::task_arena::automatic) {}

}  // namespace vbnoise
