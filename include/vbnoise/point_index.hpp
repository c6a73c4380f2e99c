// Neighbourhood queries: one k-d tree (nanoflann) over a point set, built once.
#pragma once

#include <tbb/task_arena.h>
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace vbnoise {

/// A k-d tree over `points`, which must outlive it. Queries are const and thread-safe.
class PointIndex {
 public:
  explicit PointIndex(std::span<const Eigen::Vector3d> points);
  ~PointIndex();
  PointIndex(const PointIndex&) = delete;
  PointIndex& operator=(const PointIndex&) = delete;

  /// The `k` nearest points to `query` (itself included when it is a point of the set),
  /// nearest first, ties by lower index: a function of the points alone, never of the tree's
  /// shape. Outputs: indices and squared distances, resized to the number found.
  void k_nearest(const Eigen::Vector3d& query, int k, std::vector<std::uint32_t>& indices,
                 std::vector<double>& squared_distances) const;

  /// Every point within Euclidean distance `radius` of `query`, in unspecified order, as
  /// (index, squared distance) pairs.
  void within_radius(const Eigen::Vector3d& query, double radius,
                     std::vector<std::pair<std::uint32_t, double>>& matches) const;

  std::span<const Eigen::Vector3d> points() const { return points_; }

 private:
  struct Tree;
  std::span<const Eigen::Vector3d> points_;
  std::unique_ptr<Tree> tree_;
};

/// The points that share their position exactly with another point, run by run (a run: one
/// position's points, ascending). A k-d tree query from inside a run of m duplicates visits all
/// m (they tie), so m queries would cost m^2: a run is queried once.
struct CoincidentRuns {
  std::vector<std::uint32_t> points;  // run j: points[start[j] .. start[j + 1])
  std::vector<std::size_t> start{0};
};

/// The runs of `points` (sorted in parallel in `arena`).
CoincidentRuns coincident_runs(std::span<const Eigen::Vector3d> points, tbb::task_arena& arena);

/// For each point of `runs`, the distance to the nearest point at another position (input
/// units; +inf when the index holds no other position); NaN for every other point, whose
/// nearest other point (a 2-nearest query) is already at another position.
std::vector<double> coincident_spacing(const PointIndex& index, const CoincidentRuns& runs,
                                       tbb::task_arena& arena);

/// Mean distance from each point to the nearest point at another position: the paper's unit d.
/// A point's exact duplicates are not its neighbours: with each point written twice, d had been
/// 0. Runs on `threads` threads (0 = all).
double mean_nearest_neighbour_distance(const PointIndex& index, int threads = 0);

}  // namespace vbnoise
