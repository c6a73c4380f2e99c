#include "vbnoise/point_index.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>
#include <nanoflann.hpp>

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
  indices.resize(k);
  squared_distances.resize(k);
  const std::size_t found =
      tree_->tree.knnSearch(query.data(), k, indices.data(), squared_distances.data());
  indices.resize(found);
  squared_distances.resize(found);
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

double mean_nearest_neighbour_distance(const PointIndex& index, int threads) {
  const auto points = index.points();
  if (points.size() < 2) return 0.0;
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  // Fixed grain and a deterministic reduction tree: the sum does not depend on threads.
  const double total = arena.execute([&] {
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, points.size(), 1024), 0.0,
        [&](const tbb::blocked_range<std::size_t>& range, double sum) {
          std::vector<std::uint32_t> indices;
          std::vector<double> distances;
          for (std::size_t i = range.begin(); i != range.end(); ++i) {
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
