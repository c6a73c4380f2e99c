#include "vbnoise/thread_arena.hpp"

#include <gtest/gtest.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace {

/// How many of `tasks` tasks, run by parallel_for in `arena` one per thread, met at once:
/// each waits (up to 5 s) until all have started, so only as many threads as the arena really
/// has can be there together.
int tasks_met_at_once(vbnoise::ThreadArena& arena, int tasks) {
  std::atomic<int> started{0};
  std::atomic<int> met{0};
  arena.execute([&] {
    tbb::parallel_for(
        0, tasks,
        [&](int) {
          started.fetch_add(1);
          const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
          while (started.load() < tasks && std::chrono::steady_clock::now() < until) {
            std::this_thread::yield();
          }
          if (started.load() >= tasks) met.fetch_add(1);
        },
        tbb::simple_partitioner());
  });
  return met.load();
}

TEST(ThreadArena, HasEveryThreadAskedForEvenBeyondTheCores) {
  const int threads = tbb::info::default_concurrency() + 2;
  vbnoise::ThreadArena arena(threads);
  EXPECT_EQ(arena.arena().max_concurrency(), threads);
  // A plain task_arena of this size runs on default_concurrency() threads only: its first
  // tasks would wait out the 5 s and fail to meet.
  EXPECT_EQ(tasks_met_at_once(arena, threads), threads);
}

TEST(ThreadArena, AnArenaAliveBesideItDoesNotCapIt) {
  // oneTBB applies the least of the live limits: with a limit per arena, the smaller arena
  // alive beside a larger one (two Python threads estimating at once) capped the larger one.
  const int cores = tbb::info::default_concurrency();
  vbnoise::ThreadArena smaller(cores + 1);
  vbnoise::ThreadArena larger(cores + 3);
  EXPECT_EQ(tasks_met_at_once(larger, cores + 3), cores + 3);
  EXPECT_EQ(tasks_met_at_once(smaller, cores + 1), cores + 1);
}

TEST(ThreadArena, OneThreadAndTheDefault) {
  vbnoise::ThreadArena one(1);
  EXPECT_EQ(one.arena().max_concurrency(), 1);
  vbnoise::ThreadArena every(0);
  EXPECT_EQ(every.arena().max_concurrency(), tbb::info::default_concurrency());
  EXPECT_EQ(one.execute([] { return 7; }), 7);
}

}  // namespace
