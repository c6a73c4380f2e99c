// The record of the temporaries held now: fixed slots that a signal handler can read.
#include "vbnoise/io/temporaries.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <cstring>
#include <string>

#include "formats.hpp"

namespace vbnoise::io {
namespace {

constexpr std::size_t kSlots = 64;        // outputs being written at once, in one process
constexpr std::size_t kPathBytes = 4096;  // PATH_MAX on Linux

enum SlotState : int { kFree = 0, kFilling = 1, kHeld = 2 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};

std::array<Slot, kSlots> g_slots;

}  // namespace

namespace detail {

void remember_temporary(const std::filesystem::path& temp) {
  const std::string& path = temp.native();
  if (path.size() >= kPathBytes) return;
  for (Slot& slot : g_slots) {
    int expected = kFree;
    if (!slot.state.compare_exchange_strong(expected, kFilling)) continue;
    std::memcpy(slot.path, path.c_str(), path.size() + 1);
    slot.state.store(kHeld, std::memory_order_release);
    return;
  }
  // More than kSlots at once: this one is not removed on a signal (its writer still removes it).
}

void forget_temporary(const std::filesystem::path& temp) {
  const std::string& path = temp.native();
  for (Slot& slot : g_slots) {
    if (slot.state.load(std::memory_order_acquire) != kHeld) continue;
    if (std::strcmp(slot.path, path.c_str()) != 0) continue;
    int expected = kHeld;
    if (slot.state.compare_exchange_strong(expected, kFilling)) slot.state.store(kFree);
    return;
  }
}

}  // namespace detail

void remove_temporaries_now() noexcept {
  for (Slot& slot : g_slots) {
    if (slot.state.load(std::memory_order_acquire) == kHeld) ::unlink(slot.path);
  }
}

}  // namespace vbnoise::io
