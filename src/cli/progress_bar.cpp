#include "progress_bar.hpp"

#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace vbnoise::cli {

bool stderr_is_terminal() {
  return ::isatty(STDERR_FILENO) == 1;
}

void ProgressBar::update(std::string_view stage, double fraction) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (stage != stage_) {
    if (!stage_.empty()) fmt::print(stderr, "\n");
    stage_ = stage;
    stage_start_ = now;
    last_percent_ = -1;
  }
  const int percent = static_cast<int>(std::floor(100.0 * std::clamp(fraction, 0.0, 1.0)));
  if (percent == last_percent_) return;
  last_percent_ = percent;
  constexpr int kWidth = 30;
  const int filled = percent * kWidth / 100;
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  const std::string eta =
      fraction > 0.01 ? fmt::format("ETA {:.0f} s", elapsed * (1.0 - fraction) / fraction) : "";
  fmt::print(stderr, "\r{:<9}[{}{}] {:3d}% {:<12}", stage, std::string(filled, '#'),
             std::string(kWidth - filled, ' '), percent, eta);
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (enabled_ && !stage_.empty()) fmt::print(stderr, "\n");
  stage_.clear();
}

}  // namespace vbnoise::cli
