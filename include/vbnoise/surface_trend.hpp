// The smooth part of a neighbourhood's heights, which diff takes away before its predictions.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <array>
#include <span>
#include <vector>

namespace vbnoise {

/// Terms of the highest trend, the sextic: (6 + 1) (6 + 2) / 2.
constexpr int kMaxTrendTerms = 28;

/// A neighbourhood's trend, one value per point; height and slope_squared are both empty when
/// the footprint cannot carry even a quadric.
struct SurfaceTrend {
  using Normal =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTrendTerms, kMaxTrendTerms>;
  std::vector<double> height;         // T(x, y): the sextic's value (the quartic's or the
                                      // quadric's where the footprint cannot carry it), input
                                      // units
  std::vector<double> slope_squared;  // |grad Q(x, y)|^2 of the quadric Q, dimensionless
  int degree = 0;                     // of T: 6, 4 or 2 (0: no trend)
  double r = 1.0;                     // T's terms are monomials of u = x / r, v = y / r
  Eigen::LDLT<Normal> normal;         // of T's normal equations, sum over the points of b b^T
                                      // with b the terms at the point
};

/// The least-squares polynomial height fields over all `points` (local frame: z along the
/// normal; input units), in u = x / r, v = y / r with r the fit's radius:
/// - height: the sextic T (28 terms), which follows the curvature's change across the
///   neighbourhood (with no noise, a sphere read 0.0000016 d after a quartic and 0.00000001 d
///   after the sextic). The sextic is kept only when the smallest pivot of its LDLT is at least
///   1e-5 of the largest: on a coarse mesh's slivers a sextic that is barely posed bends between
///   the rows of vertices. Else the quartic (15 terms), else the quadric, each refused below
///   1e-9;
/// - slope_squared: the quadric Q's squared slope. A quartic's slope is noisier: used for the
///   tilt factor 1 + |grad|^2 it read the vertex meshes 3-4 points lower at 2 d of noise.
SurfaceTrend surface_trend(std::span<const Eigen::Vector3d> points, double r);

/// A combination of the trend's terms, g = sum_j c_j b(p_j), b(p) the terms at point p (the
/// first trend.normal.rows() entries are used).
using TrendTerms = std::array<double, kMaxTrendTerms>;

/// Adds c b(`point`) to `g` (`point` in the frame of surface_trend's points; nothing without a
/// trend): absorbed_variance's g, built one point at a time with no buffer of points.
void add_trend_terms(const SurfaceTrend& trend, const Eigen::Vector3d& point, double c,
                     TrendTerms& g);

/// The share of the noise of sum_j c_j z_j that the trend takes with it, for g = sum_j c_j
/// b(p_j) (add_trend_terms): the combination of the detrended heights z - T has noise variance
/// sigma^2 (sum_j c_j^2 - absorbed_variance) for independent noise of variance sigma^2, because
/// T = P z with P the projection onto the trend's terms. absorbed_variance = g^T (B^T B)^-1 g.
/// 0 without a trend.
double absorbed_variance(const SurfaceTrend& trend, TrendTerms g);

}  // namespace vbnoise
