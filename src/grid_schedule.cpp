#include "vbnoise/grid_schedule.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numbers>

#include "vbnoise/first_touch.hpp"
#include "vbnoise/thread_arena.hpp"

namespace vbnoise {

CellKey top_cell(const Eigen::Vector3d& p, double cell) {
  return (p.array() / cell).floor().cast<std::int64_t>();
}

namespace {

/// A cube of the octree: its corner, side and points (by increasing index).
struct Cell {
  Eigen::Vector3d lo;
  double side;
  std::span<std::uint32_t> points;
  int depth;
};

/// Builds the fits of one top cell: each leaf of its octree becomes one fit.
class CellSplitter {
 public:
  CellSplitter(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
               const GridScheduleOptions& options, const Box& loaded)
      : index_(index), normals_(normals), options_(options), loaded_(loaded) {}

  /// Appends the leaves' fit inputs of `cell` to `fits`, and their points to `leaves` (each a
  /// span of the top cell's points, which the octants reorder in place); counts the escaped
  /// neighbourhoods.
  void split(const Cell& cell, std::vector<FitInput>& fits,
             std::vector<std::span<const std::uint32_t>>& leaves, std::size_t& escaped) {
    const std::uint32_t centre = nearest_to_middle(cell);
    FitInput input = fit_input(index_, normals_, centre, options_.input, scratch_);
    const auto points = index_.points();
    if (!loaded_.holds_ball(points[centre], std::numbers::sqrt3 * input.radius)) ++escaped;
    if (cell.depth >= options_.max_depth || cell.points.size() == 1 || is_leaf(cell, input)) {
      fits.push_back(std::move(input));
      leaves.push_back(cell.points);
      return;
    }
    // Octants by the middle, each keeping the index order (a stable counting sort).
    const Eigen::Vector3d middle = cell.lo + Eigen::Vector3d::Constant(0.5 * cell.side);
    std::array<std::size_t, 9> start{};
    octant_.resize(cell.points.size());
    for (std::size_t j = 0; j < cell.points.size(); ++j) {
      octant_[j] = octant(points[cell.points[j]], middle);
      ++start[octant_[j] + 1];
    }
    for (int o = 0; o < 8; ++o) start[o + 1] += start[o];
    std::vector<std::uint32_t> sorted(cell.points.size());
    std::array<std::size_t, 8> next;
    std::copy(start.begin(), start.begin() + 8, next.begin());
    for (std::size_t j = 0; j < cell.points.size(); ++j)
      sorted[next[octant_[j]]++] = cell.points[j];
    std::copy(sorted.begin(), sorted.end(), cell.points.begin());
    for (int o = 0; o < 8; ++o) {
      if (start[o] == start[o + 1]) continue;
      Eigen::Vector3d lo = cell.lo;
      for (int axis = 0; axis < 3; ++axis) {
        if (o & (1 << axis)) lo[axis] = middle[axis];
      }
      split({lo, 0.5 * cell.side, cell.points.subspan(start[o], start[o + 1] - start[o]),
             cell.depth + 1},
            fits, leaves, escaped);
    }
  }

 private:
  static int octant(const Eigen::Vector3d& p, const Eigen::Vector3d& middle) {
    return (p.x() >= middle.x() ? 1 : 0) | (p.y() >= middle.y() ? 2 : 0) |
           (p.z() >= middle.z() ? 4 : 0);
  }

  /// The cell's point nearest its middle; the first (lowest index) among equals.
  std::uint32_t nearest_to_middle(const Cell& cell) const {
    const auto points = index_.points();
    const Eigen::Vector3d middle = cell.lo + Eigen::Vector3d::Constant(0.5 * cell.side);
    std::uint32_t best = cell.points.front();
    double best_distance = (points[best] - middle).squaredNorm();
    for (std::uint32_t i : cell.points.subspan(1)) {
      const double distance = (points[i] - middle).squaredNorm();
      if (distance < best_distance) {
        best = i;
        best_distance = distance;
      }
    }
    return best;
  }

  /// Every point of the cell is a member of the fit and within leaf_reach r of its centre.
  bool is_leaf(const Cell& cell, const FitInput& input) {
    if (!(input.radius > 0.0)) return true;  // k + 1 coincident points: nothing to split
    const auto points = index_.points();
    const Eigen::Vector3d& centre = points[input.centre];
    const double reach2 = std::pow(options_.leaf_reach * input.radius, 2);
    for (std::uint32_t i : cell.points) {
      if ((points[i] - centre).squaredNorm() > reach2) return false;
    }
    members_.assign(input.members.begin(), input.members.end());
    std::sort(members_.begin(), members_.end());
    return std::includes(members_.begin(), members_.end(), cell.points.begin(), cell.points.end());
  }

  const PointIndex& index_;
  std::span<const Eigen::Vector3d> normals_;
  const GridScheduleOptions& options_;
  const Box& loaded_;
  FitInputScratch scratch_;
  std::vector<int> octant_;
  std::vector<std::uint32_t> members_;
};

/// The scheduled points grouped by top cell: `order` holds them by (cell, index), and
/// `cells` the start of each cell's run in it (plus the end).
struct TopCells {
  std::vector<std::uint32_t> order;
  std::vector<std::size_t> starts;
  std::vector<CellKey> keys;
};

TopCells group_by_top_cell(std::span<const Eigen::Vector3d> points,
                           std::span<const std::uint8_t> owned, double cell,
                           tbb::task_arena& arena) {
  std::vector<std::pair<CellKey, std::uint32_t>> keyed;
  reserve_touched(keyed, points.size(), arena);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (owned.empty() || owned[i]) {
      keyed.emplace_back(top_cell(points[i], cell), static_cast<std::uint32_t>(i));
    }
  }
  const auto less = [](const std::pair<CellKey, std::uint32_t>& a,
                       const std::pair<CellKey, std::uint32_t>& b) {
    for (int axis = 0; axis < 3; ++axis) {
      if (a.first[axis] != b.first[axis]) return a.first[axis] < b.first[axis];
    }
    return a.second < b.second;
  };
  // A total order (the indices differ): any sort gives the same result, so a parallel one.
  tbb::parallel_sort(keyed.begin(), keyed.end(), less);
  TopCells cells;
  cells.order.reserve(keyed.size());
  for (std::size_t j = 0; j < keyed.size(); ++j) {
    if (j == 0 || (keyed[j].first != keyed[j - 1].first).any()) {
      cells.starts.push_back(j);
      cells.keys.push_back(keyed[j].first);
    }
    cells.order.push_back(keyed[j].second);
  }
  cells.starts.push_back(keyed.size());
  return cells;
}

}  // namespace

Schedule grid_schedule(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                       const GridScheduleOptions& options, std::span<const std::uint8_t> owned,
                       const Box& loaded, const ScheduleProgress& progress, bool& cancelled,
                       int threads) {
  const auto points = index.points();
  Schedule schedule;
  cancelled = false;
  ThreadArena arena_threads(threads);
  tbb::task_arena& arena = arena_threads.arena();
  TopCells cells =
      arena.execute([&] { return group_by_top_cell(points, owned, options.cell, arena); });
  const std::size_t count = cells.keys.size();
  std::vector<std::vector<FitInput>> fits(count);
  std::vector<std::vector<std::span<const std::uint32_t>>> leaves(count);
  std::vector<std::size_t> escaped(count, 0);
  tbb::enumerable_thread_specific<CellSplitter> splitters(
      [&] { return CellSplitter(index, normals, options, loaded); });
  constexpr std::size_t kBatch = 1024;  // top cells per progress report
  for (std::size_t begin = 0; begin < count; begin += kBatch) {
    const std::size_t end = std::min(count, begin + kBatch);
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(begin, end, 4),
          [&](const tbb::blocked_range<std::size_t>& range) {
            CellSplitter& splitter = splitters.local();
            for (std::size_t c = range.begin(); c != range.end(); ++c) {
              const std::span<std::uint32_t> members(cells.order.data() + cells.starts[c],
                                                     cells.starts[c + 1] - cells.starts[c]);
              const Eigen::Vector3d lo = cells.keys[c].cast<double>() * options.cell;
              splitter.split({lo, options.cell, members, 0}, fits[c], leaves[c], escaped[c]);
            }
          });
    });
    if (progress && !progress(double(end) / count)) {
      cancelled = true;
      return schedule;
    }
  }
  std::size_t total = 0;
  for (const std::vector<FitInput>& cell_fits : fits) total += cell_fits.size();
  reserve_touched(schedule.fits, total, arena);
  assign_touched(schedule.home, points.size(), Schedule::kNoHome, arena);
  for (std::size_t c = 0; c < count; ++c) {
    schedule.escaped += escaped[c];
    for (std::size_t leaf = 0; leaf < fits[c].size(); ++leaf) {
      for (std::uint32_t i : leaves[c][leaf]) {
        schedule.home[i] = static_cast<std::uint32_t>(schedule.fits.size());
      }
      schedule.fits.push_back(std::move(fits[c][leaf]));
    }
  }
  // Left in cell order, which is spatial: the fits then run over neighbouring points one after
  // the other, whatever the input order (tile_fits sorts their outcomes by centre).
  return schedule;
}

}  // namespace vbnoise
