// The smooth part of a neighbourhood's heights, which diff takes away before its predictions.
#pragma once

#include <Eigen/Core>

#include <span>
#include <vector>

namespace vbnoise {

/// A neighbourhood's trend, one value per point, both empty when the footprint cannot carry
/// even a quadric.
struct SurfaceTrend {
  std::vector<double> height;         // T(x, y): the quartic's value (the quadric's where the
                                      // footprint cannot carry a quartic), input units
  std::vector<double> slope_squared;  // |grad Q(x, y)|^2 of the quadric Q, dimensionless
};

/// The least-squares polynomial height fields over all `points` (local frame: z along the
/// normal; input units), in u = x / r, v = y / r with r the fit's radius:
/// - height: the quartic T (15 terms), which follows the curvature's change across the
///   neighbourhood (a torus read 0.003 d with no noise after a quadric, 0.0002 d after a
///   quartic);
/// - slope_squared: the quadric Q's squared slope. A quartic's slope is noisier: used for the
///   tilt factor 1 + |grad|^2 it read the vertex meshes 3-4 points lower at 2 d of noise.
/// A fit is refused when a pivot of its LDLT falls below 1e-9 of the largest.
SurfaceTrend surface_trend(std::span<const Eigen::Vector3d> points, double r);

}  // namespace vbnoise
