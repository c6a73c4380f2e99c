#include "vbnoise/point_index.hpp"
#include "vbnoise/thread_arena.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace vbnoise {

namespace {

/// nanoflann's dataset adaptor over a span of Eigen vectors.
struct SpanAdaptor {
  std::span<const Eigen::Vector3d> points;
  std::size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(std::size_t index, std::size_t dim) const { return points[index][dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, SpanAdaptor, double, std::uint32_t>, SpanAdaptor, 3,
    std::uint32_t>;

/// Keeps the `kept` first of the pairs (indices[j], squared_distances[j]) by distance, then by
/// index, in that order. A partial sort: a block of duplicates can tie thousands of points.
void keep_nearest_by_index(std::vector<std::uint32_t>& indices,
                           std::vector<double>& squared_distances, std::size_t kept) {
  thread_local std::vector<std::pair<double, std::uint32_t>> pairs;
  pairs.resize(indices.size());
  for (std::size_t j = 0; j < indices.size(); ++j) pairs[j] = {squared_distances[j], indices[j]};
  kept = std::min(kept, pairs.size());
  std::partial_sort(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(kept), pairs.end());
  indices.resize(kept);
  squared_distances.resize(kept);
  for (std::size_t j = 0; j < kept; ++j) {
    squared_distances[j] = pairs[j].first;
    indices[j] = pairs[j].second;
  }
}

}  // namespace

struct PointIndex::Tree {
  explicit Tree(std::span<const Eigen::Vector3d> points)
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}
  SpanAdaptor adaptor;
  KdTree tree;
};

PointIndex::PointIndex(std::span<const Eigen::Vector3d> points)
    : points_(points), tree_(std::make_unique<Tree>(points)) {}

PointIndex::~PointIndex() = default;

void PointIndex::k_nearest(const Eigen::Vector3d& query, int k, std::vector<std::uint32_t>& indices,
                           std::vector<double>& squared_distances) const {
  // One more than asked, to see whether the k-th distance is tied with the next: the tree
  // returns some of the tied points in an order that depends on its shape, and the result must
  // depend on the points only (a tile's tree differs from the whole cloud's).
  const std::size_t asked = std::min<std::size_t>(static_cast<std::size_t>(k) + 1, points_.size());
  thread_local std::vector<std::pair<std::uint32_t, double>> items;
  indices.resize(asked);
  squared_distances.resize(asked);
  const std::size_t found =
      tree_->tree.knnSearch(query.data(), asked, indices.data(), squared_distances.data());
  indices.resize(found);
  squared_distances.resize(found);
  const std::size_t kept = std::min<std::size_t>(static_cast<std::size_t>(k), found);
  if (kept < found && squared_distances[kept - 1] == squared_distances[kept]) {
    // A tie across the k-th place: every point at that distance, then the lowest indices.
    tree_->tree.radiusSearch(
        query.data(),
        std::nextafter(squared_distances[kept - 1], std::numeric_limits<double>::infinity()), items,
        nanoflann::SearchParams(32, 0.0f, false));
    indices.resize(items.size());
    squared_distances.resize(items.size());
    for (std::size_t j = 0; j < items.size(); ++j) {
      indices[j] = items[j].first;
      squared_distances[j] = items[j].second;
    }
  }
  keep_nearest_by_index(indices, squared_distances, kept);
}

void PointIndex::within_radius(const Eigen::Vector3d& query, double radius,
                               std::vector<std::pair<std::uint32_t, double>>& matches) const {
  matches.clear();
  // nanoflann's L2 metric works on squared distances, so the radius is squared too; it keeps
  // distances strictly below it, so the next double up makes the ball closed.
  const double squared = std::nextafter(radius * radius, std::numeric_limits<double>::infinity());
  tree_->tree.radiusSearch(query.data(), squared, matches,
                           nanoflann::SearchParams(32, 0.0f, false));
}

CoincidentRuns coincident_runs(std::span<const Eigen::Vector3d> points, tbb::task_arena& arena) {
  std::vector<std::uint32_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
  const auto less = [&](std::uint32_t a, std::uint32_t b) {
    const Eigen::Vector3d &p = points[a], &q = points[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  arena.execute([&] { tbb::parallel_sort(order.begin(), order.end(), less); });
  CoincidentRuns runs;
  for (std::size_t first = 0; first < order.size();) {
    std::size_t last = first + 1;
    while (last < order.size() && points[order[last]] == points[order[first]]) ++last;
    if (last - first > 1) {
      runs.points.insert(runs.points.end(), order.begin() + static_cast<std::ptrdiff_t>(first),
                         order.begin() + static_cast<std::ptrdiff_t>(last));
      runs.start.push_back(runs.points.size());
    }
    first = last;
  }
  return runs;
}

std::vector<double> coincident_spacing(const PointIndex& index, const CoincidentRuns& runs,
                                       tbb::task_arena& arena) {
  const auto points = index.points();
  std::vector<double> spacing(points.size(), std::numeric_limits<double>::quiet_NaN());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, runs.start.size() - 1, [&](std::size_t j) {
      const std::size_t size = runs.start[j + 1] - runs.start[j];
      std::vector<std::uint32_t> indices;
      std::vector<double> distances;
      // The run's points come first (distance 0), then the nearest point elsewhere.
      index.k_nearest(points[runs.points[runs.start[j]]], static_cast<int>(size) + 1, indices,
                      distances);
      // None elsewhere in the index (a tile holding that position only): infinite, so that a
      // tile widens its halo rather than count 0.
      const double distance = distances.size() > size ? std::sqrt(distances[size])
                                                      : std::numeric_limits<double>::infinity();
      for (std::size_t t = runs.start[j]; t < runs.start[j + 1]; ++t) {
        spacing[runs.points[t]] = distance;
      }
    });
  });
  return spacing;
}

double mean_nearest_neighbour_distance(const PointIndex& index, int threads) {
  const auto points = index.points();
  if (points.size() < 2) return 0.0;
  ThreadArena arena_threads(threads);
  tbb::task_arena& arena = arena_threads.arena();
  const std::vector<double> twins =
      coincident_spacing(index, coincident_runs(points, arena), arena);
  // Fixed grain and a deterministic reduction tree: the sum does not depend on threads.
  const double total = arena.execute([&] {
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, points.size(), 1024), 0.0,
        [&](const tbb::blocked_range<std::size_t>& range, double sum) {
          std::vector<std::uint32_t> indices;
          std::vector<double> distances;
          for (std::size_t i = range.begin(); i != range.end(); ++i) {
            if (!std::isnan(twins[i])) {
              sum += std::isinf(twins[i]) ? 0.0 : twins[i];  // inf: every point coincides
              continue;
            }
            index.k_nearest(points[i], 2, indices, distances);
            sum += std::sqrt(distances.back());
          }
          return sum;
        },
        std::plus<double>());
  });
  return total / static_cast<double>(points.size());
}

}  // namespace vbnoise
