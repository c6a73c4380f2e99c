#include "vbnoise/schedule.hpp"
#include "vbnoise/thread_arena.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <optional>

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

// Candidates looked at per window of the speculative sweep.
constexpr std::size_t kWindow = 256;

/// One sweep at threshold lmax, exactly as the sequential algorithm: in point order, a point
/// with coverage < lmax becomes a centre. To use the threads, the fit inputs of the points
/// likely to become centres (by their coverage plus the bells of the likely centres before
/// them) are computed ahead, in parallel, a window at a time; the decisions
/// are still taken in order against the current coverage, and a point whose prediction was
/// wrong is computed on the spot. The predictions change the speed, never the result, since a
/// fit input depends on geometry only.
class Sweep {
 public:
  Sweep(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
        const FitInputOptions& options, std::span<const std::uint8_t> candidates,
        tbb::task_arena& arena, Schedule& schedule)
      : index_(index),
        normals_(normals),
        options_(options),
        candidates_mask_(candidates),
        arena_(arena),
        schedule_(schedule) {}

  /// Sweeps points [begin, end) at threshold lmax; returns the end of what was swept.
  void run(std::size_t begin, std::size_t end, double lmax) {
    std::size_t next = begin;
    while (next < end) next = window(next, end, lmax);
  }

  double typical_radius = 0.0;  // r of the latest centre, for the predictions

 private:
  /// Collects up to kWindow candidates from `next`, precomputes the likely centres, then
  /// decides them in order. Returns the first point after the window.
  std::size_t window(std::size_t next, std::size_t end, double lmax) {
    const auto points = index_.points();
    candidates_.clear();
    predicted_centres_.clear();
    for (; next < end && candidates_.size() < kWindow; ++next) {
      if (schedule_.coverage[next] >= lmax) continue;  // covered now, so covered then
      if (!candidates_mask_.empty() && !candidates_mask_[next]) continue;
      const bool likely = predicted_coverage(next) < lmax;
      if (likely) predicted_centres_.push_back(next);
      candidates_.push_back({static_cast<std::uint32_t>(next), likely});
    }
    precompute();
    std::size_t slot = 0;
    for (const Candidate& candidate : candidates_) {
      std::optional<FitInput> input;
      if (candidate.precomputed) input = std::move(precomputed_[slot++]);
      if (schedule_.coverage[candidate.point] >= lmax) {
        if (input) ++schedule_.wasted;
        continue;
      }
      if (!input) {
        ++schedule_.in_order;
        input = fit_input(index_, normals_, candidate.point, options_, scratch_.local());
      }
      cover(points, *input, schedule_.coverage);
      typical_radius = input->radius;
      schedule_.fits.push_back(std::move(*input));
    }
    return next;
  }

  /// The coverage `point` would have if every earlier likely centre of the window became one,
  /// with the latest centre's r standing for theirs.
  double predicted_coverage(std::size_t point) const {
    const auto points = index_.points();
    const double reach2 = typical_radius * typical_radius;
    double coverage = schedule_.coverage[point];
    for (std::uint32_t c : predicted_centres_) {
      const double distance2 = (points[c] - points[point]).squaredNorm();
      if (distance2 < reach2) coverage += bell_weight(std::sqrt(distance2), typical_radius);
    }
    return coverage;
  }

  void precompute() {
    precomputed_.resize(predicted_centres_.size());
    schedule_.precomputed += predicted_centres_.size();
    arena_.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, predicted_centres_.size(), 4),
                        [&](const tbb::blocked_range<std::size_t>& range) {
                          FitInputScratch& scratch = scratch_.local();
                          for (std::size_t j = range.begin(); j != range.end(); ++j) {
                            precomputed_[j] = fit_input(index_, normals_, predicted_centres_[j],
                                                        options_, scratch);
                          }
                        });
    });
  }

  struct Candidate {
    std::uint32_t point;
    bool precomputed;
  };

  const PointIndex& index_;
  std::span<const Eigen::Vector3d> normals_;
  const FitInputOptions& options_;
  std::span<const std::uint8_t> candidates_mask_;
  tbb::task_arena& arena_;
  Schedule& schedule_;
  std::vector<Candidate> candidates_;
  std::vector<std::uint32_t> predicted_centres_;
  std::vector<FitInput> precomputed_;
  tbb::enumerable_thread_specific<FitInputScratch> scratch_;
};

}  // namespace

Schedule schedule_fits(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                       const ScheduleOptions& options, const ScheduleProgress& progress,
                       bool& cancelled, int threads) {
  const std::size_t count = index.points().size();
  Schedule schedule;
  schedule.coverage.assign(count, 0.0);
  cancelled = false;
  ThreadArena arena_threads(threads);
  tbb::task_arena& arena = arena_threads.arena();
  Sweep sweep(index, normals, options.input, options.candidates, arena, schedule);
  const int levels = static_cast<int>(std::lround(1.0 / options.lmax_step));
  constexpr std::size_t kProgressBlock = 16384;  // points per progress report
  for (int level = 1; level <= levels; ++level) {
    // Lmax from the level number, not by repeated addition, so 10 x 0.1 is exactly 1.
    const double lmax = level == levels ? 1.0 : level * options.lmax_step;
    for (std::size_t begin = 0; begin < count; begin += kProgressBlock) {
      sweep.run(begin, std::min(count, begin + kProgressBlock), lmax);
      const double done = (level - 1 + double(std::min(count, begin + kProgressBlock)) / count);
      if (progress && !progress(done / levels)) {
        cancelled = true;
        return schedule;
      }
    }
  }
  return schedule;
}

}  // namespace vbnoise
