// The covering schedule of Section 5 (method.md §4): which points become fit centres.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "vbnoise/fit_input.hpp"

namespace vbnoise {

/// Options of the schedule.
struct ScheduleOptions {
  FitInputOptions input;  // how each centre's neighbourhood is chosen
  double lmax_step =
      0.1;  // thresholds Lmax = step, 2 step, ..., 1 (round(1/step) levels, the last 1)
  std::span<const std::uint8_t> candidates;  // empty (every point), or a flag per point: only
                                             // flagged points may become centres (a tile's core)
};

/// The centres in the order they were chosen, with their fit inputs, and the coverage.
struct Schedule {
  std::vector<FitInput> fits;       // schedule order: the merge runs in this order
  std::vector<double> coverage;     // L per point (Eq. 28), from every scheduled fit (sweeps;
                                    // the grid schedule leaves it empty, the merge computes it)
  std::size_t precomputed = 0;      // neighbourhoods computed ahead, in parallel
  std::size_t wasted = 0;           // of those, points covered before their turn (not centres)
  std::size_t in_order = 0;         // centres predicted covered, computed at their turn (serially)
  std::size_t escaped = 0;          // grid schedule: neighbourhoods that left the loaded region
  std::vector<std::uint32_t> home;  // grid schedule: per point, the fit of its leaf cell, or
                                    // kNoHome (a point of no scheduled cell)
  static constexpr std::uint32_t kNoHome = 0xffffffffu;
};

/// Called with the fraction done in [0, 1]; returning false cancels.
using ScheduleProgress = std::function<bool(double)>;

/// Sequential sweeps over the points for Lmax = step, 2 step, ..., 1: a point whose coverage L
/// is below Lmax becomes a centre, and every member of its fit adds bell(|P_i - P|, r) to L.
/// The choice depends on geometry only, never on fit results (method.md §4, exact parallel
/// form), so the fits can run afterwards in any order. The sweeps are this sequential
/// algorithm exactly; `threads` (0 = all cores) only precompute, speculatively, the
/// neighbourhoods of the points likely to become centres, and never change the result.
/// Returns the partial schedule when `progress` cancels (check `cancelled`).
Schedule schedule_fits(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                       const ScheduleOptions& options, const ScheduleProgress& progress,
                       bool& cancelled, int threads = 0);

}  // namespace vbnoise
