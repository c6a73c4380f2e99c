// Neighbourhood queries: one k-d tree (nanoflann) over a point set, built once.
#pragma once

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

/// Mean distance from each point to its nearest other point: the paper's unit d.
/// Coincident duplicates count with distance 0. Runs on `threads` threads (0 = all).
double mean_nearest_neighbour_distance(const PointIndex& index, int threads = 0);

}  // namespace vbnoise
