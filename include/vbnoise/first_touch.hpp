// Large buffers faulted in by every thread of an arena, not by the one that fills them.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstddef>
#include <vector>

namespace vbnoise {

/// Reserves room for `count` elements in `values` (as vector::reserve) and writes one byte of
/// every page of the room beyond size() from the threads of `arena`, in parallel. The bytes
/// written are unspecified: the elements are constructed afterwards as usual (assign,
/// push_back), which then finds the pages present.
///
/// Why: the first write to a fresh page faults, and the kernel clears the page then (2 MiB at a
/// time with huge pages). On the development VM that costs about 2.4 ms a MiB of memory new to
/// the VM (the host backs it then), 0.06 ms of memory it used before. When one thread
/// fills a buffer of tens of MiB, as assign or a push_back loop does, the other threads wait
/// through all of its faults; touched here, the faults are shared (docs/performance.md).
template <class T>
void reserve_touched(std::vector<T>& values, std::size_t count, tbb::task_arena& arena) {
  values.reserve(count);
  volatile unsigned char* room =
      reinterpret_cast<unsigned char*>(values.data()) + values.size() * sizeof(T);
  const std::size_t length = (values.capacity() - values.size()) * sizeof(T);
  constexpr std::size_t kPage = 4096;
  constexpr std::size_t kGrain = std::size_t{1} << 21;  // bytes a task: one huge page
  if (length < kGrain) return;  // one task's worth: one thread would fault it all anyway
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, length, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t at = range.begin(); at < range.end(); at += kPage) {
                          room[at] = 0;
                        }
                      });
  });
}

/// `values` = `count` copies of `value` (vector::assign), its pages faulted in first as
/// reserve_touched does.
template <class T>
void assign_touched(std::vector<T>& values, std::size_t count, const T& value,
                    tbb::task_arena& arena) {
  reserve_touched(values, count, arena);
  values.assign(count, value);
}

}  // namespace vbnoise
