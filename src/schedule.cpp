#include "vbnoise/schedule.hpp"

#include <cmath>

namespace vbnoise {

namespace {

/// Adds the bell weights of one fit to the coverage of its members (Eq. 28).
void cover(std::span<const Eigen::Vector3d> points, const FitInput& input,
           std::vector<double>& coverage) {
  const Eigen::Vector3d& centre = points[input.centre];
  for (std::uint32_t i : input.members) {
    coverage[i] += bell_weight((points[i] - centre).norm(), input.radius);
  }
}

}  // namespace

Schedule schedule_fits(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                       const ScheduleOptions& options, const ScheduleProgress& progress,
                       bool& cancelled) {
  const auto points = index.points();
  const std::size_t count = points.size();
  Schedule schedule;
  schedule.coverage.assign(count, 0.0);
  cancelled = false;
  FitInputScratch scratch;
  const int levels = static_cast<int>(std::lround(1.0 / options.lmax_step));
  for (int level = 1; level <= levels; ++level) {
    // Lmax from the level number, not by repeated addition, so 10 x 0.1 is exactly 1.
    const double lmax = level == levels ? 1.0 : level * options.lmax_step;
    for (std::size_t i = 0; i < count; ++i) {
      if (schedule.coverage[i] >= lmax) continue;
      schedule.fits.push_back(fit_input(index, normals, static_cast<std::uint32_t>(i),
                                        options.input, scratch));
      cover(points, schedule.fits.back(), schedule.coverage);
      if (progress && (i & 4095) == 0 &&
          !progress((level - 1 + double(i) / count) / levels)) {
        cancelled = true;
        return schedule;
      }
    }
  }
  return schedule;
}

}  // namespace vbnoise
