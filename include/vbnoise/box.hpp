// An axis-aligned box: the region a tile holds.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <span>

namespace vbnoise {

/// An axis-aligned box, closed; the default box is all of space.
struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  /// Whether the ball of radius `radius` around `centre` lies strictly inside.
  bool holds_ball(const Eigen::Vector3d& centre, double radius) const {
    return ((centre.array() - radius) > lo.array()).all() &&
           ((centre.array() + radius) < hi.array()).all();
  }
  /// Whether the box is all of space (nothing lies outside it).
  bool is_everything() const {
    return (lo.array() == -std::numeric_limits<double>::infinity()).all() &&
           (hi.array() == std::numeric_limits<double>::infinity()).all();
  }
  bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

/// The smallest box holding `points` (the default box, all of space, when there are none).
inline Box bounding_box(std::span<const Eigen::Vector3d> points) {
  if (points.empty()) return {};
  Box box{points.front(), points.front()};
  for (const Eigen::Vector3d& p : points) {
    box.lo = box.lo.cwiseMin(p);
    box.hi = box.hi.cwiseMax(p);
  }
  return box;
}

}  // namespace vbnoise
