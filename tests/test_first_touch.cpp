#include "vbnoise/first_touch.hpp"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace {

/// Pages of [begin, begin + length) that are not resident (mincore).
std::size_t pages_not_resident(const void* begin, std::size_t length) {
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t first = reinterpret_cast<std::uintptr_t>(begin) / page * page;
  const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(begin) + length;
  std::vector<unsigned char> resident((end - first + page - 1) / page);
  if (::mincore(reinterpret_cast<void*>(first), end - first, resident.data()) != 0) {
    return resident.size();
  }
  std::size_t missing = 0;
  for (unsigned char flags : resident) missing += (flags & 1) ? 0 : 1;
  return missing;
}

TEST(FirstTouch, ReservesAndFaultsInEveryPageOfTheRoom) {
  tbb::task_arena arena(2);
  std::vector<double> values = {1.0, 2.0, 3.0};
  constexpr std::size_t kCount = std::size_t{1} << 22;  // 32 MiB: a fresh mapping
  vbnoise::reserve_touched(values, kCount, arena);
  ASSERT_GE(values.capacity(), kCount);
  EXPECT_EQ(values, (std::vector<double>{1.0, 2.0, 3.0}));  // the elements are kept
  // The last page may hold the allocation's end only partly: every page before it is in.
  const std::size_t bytes = (values.capacity() - values.size()) * sizeof(double);
  EXPECT_LE(pages_not_resident(values.data() + values.size(), bytes), 1u);
  values.assign(kCount, 0.5);  // and the room takes elements as usual
  EXPECT_EQ(values[kCount - 1], 0.5);
}

TEST(FirstTouch, AssignFillsTheTouchedRoom) {
  tbb::task_arena arena(2);
  std::vector<double> values = {9.0};
  constexpr std::size_t kCount = std::size_t{1} << 20;  // 8 MiB: several tasks
  vbnoise::assign_touched(values, kCount, -1.0, arena);
  ASSERT_EQ(values.size(), kCount);
  EXPECT_EQ(values.front(), -1.0);
  EXPECT_EQ(values.back(), -1.0);
  EXPECT_EQ(std::count(values.begin(), values.end(), -1.0), static_cast<long>(kCount));
}

TEST(FirstTouch, LeavesAVectorWithRoomEnoughAsItIs) {
  tbb::task_arena arena(1);
  std::vector<int> values(1000, 7);
  const int* data = values.data();
  vbnoise::reserve_touched(values, 10, arena);
  EXPECT_EQ(values.data(), data);
  EXPECT_EQ(values, std::vector<int>(1000, 7));
}

}  // namespace
