#include "vbnoise/diff_pooling.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "vbnoise/diff_fit.hpp"
#include "vbnoise/first_touch.hpp"
#include "vbnoise/thread_arena.hpp"

namespace vbnoise {

namespace {

/// Reusable buffers of one thread.
struct Scratch {
  std::vector<Eigen::Vector3d> local;
  std::vector<int> selected;
  std::vector<MemberResiduals> residuals;
  std::vector<double> values;
  std::vector<int> wild;
};

/// The members of fit j that it is home to, as positions in its member list.
void home_members(const FitInput& input, std::uint32_t j, std::span<const std::uint32_t> home,
                  std::vector<int>& selected) {
  selected.clear();
  for (std::size_t k = 0; k < input.members.size(); ++k) {
    if (home[input.members[k]] == j) selected.push_back(static_cast<int>(k));
  }
}

/// Pass one for fit j: the pseudo-residuals of the members it is home to, and the reach of
/// their candidates.
void predict_home(std::span<const Eigen::Vector3d> points, const FitInput& input, std::uint32_t j,
                  std::span<const std::uint32_t> home, const DiffOptions& options, bool repeats,
                  Scratch& s, std::span<MemberResiduals> residuals, std::span<double> reach) {
  home_members(input, j, home, s.selected);
  if (s.selected.empty()) return;
  local_coordinates(points, input, s.local);
  s.residuals.resize(s.selected.size());
  s.values.resize(s.selected.size());
  predict_members(s.local, input.radius, options, s.selected, {}, s.residuals, s.values, repeats);
  // Each point has one home fit: no other fit writes its entries.
  for (std::size_t t = 0; t < s.selected.size(); ++t) {
    const std::uint32_t i = input.members[s.selected[t]];
    residuals[i] = s.residuals[t];
    reach[i] = s.values[t];
  }
}

/// A point predicted again in pass two, and its new pseudo-residuals.
using Redone = std::pair<std::uint32_t, MemberResiduals>;

/// Pass two for fit j: its wild members from their first-pass pseudo-residuals; the points it
/// is home to with a wild member within their candidates' reach, predicted again without them.
void predict_home_again(std::span<const Eigen::Vector3d> points, const FitInput& input,
                        std::uint32_t j, std::span<const std::uint32_t> home,
                        std::span<const MemberResiduals> residuals, std::span<const double> reach,
                        const DiffOptions& options, bool repeats, Scratch& s,
                        std::vector<Redone>& redone) {
  s.values.resize(input.members.size());
  for (std::size_t k = 0; k < input.members.size(); ++k) {
    s.values[k] = residuals[input.members[k]].raw;
  }
  const std::vector<char> wild = wild_points(s.values, options.exclude);
  s.wild.clear();
  for (std::size_t k = 0; k < wild.size(); ++k) {
    if (wild[k]) s.wild.push_back(static_cast<int>(k));
  }
  if (s.wild.empty()) return;
  home_members(input, j, home, s.selected);
  local_coordinates(points, input, s.local);
  std::erase_if(s.selected,
                [&](int k) { return !wild_within(s.local, s.wild, k, reach[input.members[k]]); });
  if (s.selected.empty()) return;
  s.residuals.resize(s.selected.size());
  predict_members(s.local, input.radius, options, s.selected, wild, s.residuals, {}, repeats);
  for (std::size_t t = 0; t < s.selected.size(); ++t) {
    redone.emplace_back(input.members[s.selected[t]], s.residuals[t]);
  }
}

/// Pass three for one fit: its sigma from its members' pseudo-residuals.
FitRecord pool_fit(std::span<const Eigen::Vector3d> points, const FitInput& input,
                   std::span<const MemberResiduals> residuals,
                   std::span<const std::uint32_t> copies, const DiffOptions& options, Scratch& s) {
  local_coordinates(points, input, s.local);
  FitRecord record{input.centre,
                   input.radius,
                   static_cast<int>(s.local.size()),
                   0.0,
                   0,
                   0.0,
                   neighbourhood_status(s.local, input.radius, options)};
  if (record.status == FitStatus::ok) {
    s.residuals.resize(s.local.size());
    s.values.resize(s.local.size());
    for (std::size_t k = 0; k < s.local.size(); ++k) {
      s.residuals[k] = residuals[input.members[k]];
      s.values[k] = bell_weight(std::hypot(s.local[k].x(), s.local[k].y()),
                                options.weight_radius * input.radius);
      if (!copies.empty()) s.values[k] /= copies[input.members[k]];
    }
    const DiffFit fit = pool_residuals(s.residuals, s.values, options);
    record.status = fit.status;
    record.sigma = fit.sigma;
  }
  if (record.status != FitStatus::ok) record.sigma = std::numeric_limits<double>::quiet_NaN();
  return record;
}

}  // namespace

bool diff_fits(std::span<const Eigen::Vector3d> points, std::span<const FitInput> inputs,
               std::span<const std::uint32_t> home, const DiffFitGroups& groups,
               const EstimateOptions& options, std::vector<FitRecord>& records,
               std::span<const std::uint32_t> copies) {
  ThreadArena arena_threads(options.threads);
  tbb::task_arena& arena = arena_threads.arena();
  const bool exclude = options.diff.exclude > 0.0;
  std::vector<MemberResiduals> residuals;
  assign_touched(residuals, points.size(), MemberResiduals{}, arena);
  std::vector<double> reach;
  assign_touched(reach, points.size(), -1.0, arena);
  records.assign(groups.pooled, FitRecord{});
  // Small enough that a cancel is seen within a fraction of a second (a pass costs tens of
  // microseconds a fit), large enough that the wait at the end of each batch for its last
  // fits, while the other threads idle, stays small (512 cost a few per cent of the passes).
  constexpr std::size_t kBatch = 2048;
  const std::size_t total = inputs.size() + (exclude ? groups.checked : 0) + groups.pooled;
  std::size_t done = 0;
  const auto run = [&](std::size_t count, auto&& body) {
    for (std::size_t begin = 0; begin < count; begin += kBatch) {
      const std::size_t end = std::min(count, begin + kBatch);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 8),
                          [&](const tbb::blocked_range<std::size_t>& range) {
                            // One per thread, reused from batch to batch.
                            thread_local Scratch s;
                            for (std::size_t j = range.begin(); j != range.end(); ++j) body(j, s);
                          });
      });
      done += end - begin;
      if (options.progress && !options.progress("fits", double(done) / double(total))) {
        return false;
      }
    }
    return true;
  };
  const bool predicted = run(inputs.size(), [&](std::size_t j, Scratch& s) {
    predict_home(points, inputs[j], static_cast<std::uint32_t>(j), home, options.diff,
                 !copies.empty(), s, residuals, reach);
  });
  if (!predicted) return false;
  if (exclude) {
    // Pass two reads every member's first-pass values: its new ones wait in a list per fit.
    std::vector<std::vector<Redone>> redone(groups.checked);
    const bool checked = run(groups.checked, [&](std::size_t j, Scratch& s) {
      predict_home_again(points, inputs[j], static_cast<std::uint32_t>(j), home, residuals, reach,
                         options.diff, !copies.empty(), s, redone[j]);
    });
    if (!checked) return false;
    for (const std::vector<Redone>& fit : redone) {
      for (const auto& [i, e] : fit) residuals[i] = e;
    }
  }
  return run(groups.pooled, [&](std::size_t j, Scratch& s) {
    records[j] = pool_fit(points, inputs[j], residuals, copies, options.diff, s);
  });
}

}  // namespace vbnoise
