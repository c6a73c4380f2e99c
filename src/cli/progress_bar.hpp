// A progress bar on stderr: stage, percentage and ETA, redrawn in place on a terminal.
#pragma once

#include <chrono>
#include <string>
#include <string_view>

namespace vbnoise::cli {

class ProgressBar {
 public:
  /// enabled = false makes every call a no-op.
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  /// Shows `fraction` (0..1) of `stage`; the ETA is extrapolated from the stage's start.
  void update(std::string_view stage, double fraction);
  /// Ends the bar's line.
  void finish();

 private:
  bool enabled_;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_;
  int last_percent_ = -1;
};

/// True when stderr is a terminal.
bool stderr_is_terminal();

}  // namespace vbnoise::cli
