#include "vbnoise/surface_trend.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>

#include <cmath>
#include <random>
#include <vector>

namespace vbnoise {
namespace {

/// n points uniform in the square [-r, r]^2, z from `height`.
template <class Height>
std::vector<Eigen::Vector3d> square(int n, double r, Height height, unsigned seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> side(-r, r);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double x = side(rng), y = side(rng);
    points.emplace_back(x, y, height(x, y));
  }
  return points;
}

TEST(SurfaceTrend, FollowsAQuarticExactly) {
  const double r = 0.3;
  const auto quartic = [](double x, double y) {
    return 0.2 + 0.5 * x - 0.3 * y + 1.5 * x * x - 0.7 * x * y + 2.0 * y * y + 3.0 * x * x * x -
           1.0 * x * y * y + 4.0 * x * x * x * x - 2.0 * x * x * y * y + 5.0 * y * y * y * y;
  };
  const auto points = square(130, r, quartic);
  const SurfaceTrend trend = surface_trend(points, r);
  ASSERT_EQ(trend.height.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(trend.height[i], points[i].z(), 1e-12) << i;
  }
}

TEST(SurfaceTrend, FollowsASexticExactly) {
  const double r = 0.5;
  const auto sextic = [](double x, double y) {
    return 0.1 - 0.4 * x + 1.2 * x * y + 2.0 * y * y * y - 3.0 * x * x * x * x * y +
           7.0 * x * x * x * x * x * x - 4.0 * x * x * y * y * y * y + 6.0 * y * y * y * y * y * y;
  };
  const auto points = square(200, r, sextic);
  const SurfaceTrend trend = surface_trend(points, r);
  EXPECT_EQ(trend.degree, 6);
  ASSERT_EQ(trend.height.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(trend.height[i], points[i].z(), 1e-11) << i;
  }
}

/// The design matrix of the monomials u^a v^b, a + b <= degree, in monomial order (1, u, v,
/// u^2, u v, v^2, ...), u = x / r, v = y / r.
Eigen::MatrixXd design(const std::vector<Eigen::Vector3d>& points, double r, int degree) {
  Eigen::MatrixXd b(points.size(), (degree + 1) * (degree + 2) / 2);
  for (std::size_t i = 0; i < points.size(); ++i) {
    int column = 0;
    for (int n = 0; n <= degree; ++n) {
      for (int k = 0; k <= n; ++k) {
        b(i, column++) = std::pow(points[i].x() / r, n - k) * std::pow(points[i].y() / r, k);
      }
    }
  }
  return b;
}

TEST(SurfaceTrend, FallsBackToTheQuarticWhereASexticIsIllPosed) {
  // Five lines x = -1 .. 1 carry a quartic but not a sextic (x^5 and x^6 repeat lower powers
  // there): the heights are the least-squares quartic's, by a QR of its design matrix.
  std::vector<Eigen::Vector3d> points;
  for (double x : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
    for (int k = 0; k < 20; ++k) {
      const double y = -1.0 + k / 9.5;
      points.emplace_back(x, y, std::cos(2.0 * x) + std::sin(3.0 * y) * x);
    }
  }
  const SurfaceTrend trend = surface_trend(points, 1.0);
  EXPECT_EQ(trend.degree, 4);
  ASSERT_EQ(trend.height.size(), points.size());
  const Eigen::MatrixXd b = design(points, 1.0, 4);
  Eigen::VectorXd z(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) z(i) = points[i].z();
  const Eigen::VectorXd fitted = b * b.colPivHouseholderQr().solve(z);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(trend.height[i], fitted(i), 1e-10) << i;
  }
}

TEST(SurfaceTrend, AbsorbedVarianceIsTheProjectionsShareOfACombination) {
  // a^T P a, P = B (B^T B)^-1 B^T the projection onto the sextic's terms, taken by a QR: the
  // noise variance that the trend takes from sum_j a_j z_j.
  const double r = 2.0;
  const auto saddle = [](double x, double y) { return x * y; };
  const auto points = square(150, r, saddle, 3);
  const SurfaceTrend trend = surface_trend(points, r);
  ASSERT_EQ(trend.degree, 6);
  const std::vector<int> index = {4, 17, 18, 60, 99, 149};
  const std::vector<double> coefficient = {0.3, -0.2, 0.25, 0.4, 0.25, -1.0};
  Eigen::VectorXd a = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(points.size()));
  for (std::size_t j = 0; j < index.size(); ++j) a(index[j]) = coefficient[j];
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(design(points, r, 6));
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(points.size(), 28);
  const double expected = (q.transpose() * a).squaredNorm();
  EXPECT_GT(expected, 0.01);
  TrendTerms g{};
  for (std::size_t j = 0; j < index.size(); ++j) {
    add_trend_terms(trend, points[index[j]], coefficient[j], g);
  }
  EXPECT_NEAR(absorbed_variance(trend, g), expected, 1e-10 * a.squaredNorm());
}

/// The least-squares quadric's coefficients in u = x / r, v = y / r (1, u, v, u^2, u v, v^2),
/// by a QR of the design matrix: independent of surface_trend's normal equations.
Eigen::VectorXd least_squares_quadric(const std::vector<Eigen::Vector3d>& points, double r) {
  Eigen::MatrixXd design(points.size(), 6);
  Eigen::VectorXd z(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double u = points[i].x() / r, v = points[i].y() / r;
    design.row(i) << 1.0, u, v, u * u, u * v, v * v;
    z(i) = points[i].z();
  }
  return design.colPivHouseholderQr().solve(z);
}

double quadric_at(const Eigen::VectorXd& c, double u, double v) {
  return c(0) + c(1) * u + c(2) * v + c(3) * u * u + c(4) * u * v + c(5) * v * v;
}

TEST(SurfaceTrend, SlopeIsTheLeastSquaresQuadrics) {
  // On a quartic surface the height follows the quartic and the slope the quadric's fit.
  const double r = 2.0;
  const auto points =
      square(200, r, [](double x, double y) { return 0.1 * x * x * x * x - 0.25 * y * y + x * y; });
  const SurfaceTrend trend = surface_trend(points, r);
  ASSERT_EQ(trend.slope_squared.size(), points.size());
  const Eigen::VectorXd c = least_squares_quadric(points, r);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double u = points[i].x() / r, v = points[i].y() / r;
    const double du = (c(1) + 2.0 * c(3) * u + c(4) * v) / r;
    const double dv = (c(2) + c(4) * u + 2.0 * c(5) * v) / r;
    EXPECT_NEAR(trend.slope_squared[i], du * du + dv * dv, 1e-10) << i;
    EXPECT_NEAR(trend.height[i], points[i].z(), 1e-10) << i;
  }
}

TEST(SurfaceTrend, FallsBackToTheQuadricWhereAQuarticIsIllPosed) {
  // Points on three lines x = -1, 0, 1 carry a quadric but not a quartic (x^3 and x^4 repeat
  // 1, x, x^2 there): the heights are the least-squares quadric's.
  std::vector<Eigen::Vector3d> points;
  for (double x : {-1.0, 0.0, 1.0}) {
    for (int k = 0; k < 20; ++k) {
      const double y = -1.0 + k / 9.5;
      points.emplace_back(x, y, 0.3 * x * x - 0.2 * x * y + std::sin(3.0 * y));
    }
  }
  const SurfaceTrend trend = surface_trend(points, 1.0);
  EXPECT_EQ(trend.degree, 2);
  ASSERT_EQ(trend.height.size(), points.size());
  const Eigen::VectorXd c = least_squares_quadric(points, 1.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(trend.height[i], quadric_at(c, points[i].x(), points[i].y()), 1e-10) << i;
  }
}

TEST(SurfaceTrend, NothingOnALine) {
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < 50; ++k) points.emplace_back(0.01 * k, 0.02 * k, 0.001 * k * k);
  const SurfaceTrend trend = surface_trend(points, 1.0);
  EXPECT_TRUE(trend.height.empty());
  EXPECT_TRUE(trend.slope_squared.empty());
  EXPECT_EQ(trend.degree, 0);
  TrendTerms g{};
  add_trend_terms(trend, points[0], 1.0, g);
  add_trend_terms(trend, points[1], -1.0, g);
  EXPECT_EQ(g, TrendTerms{});
  EXPECT_EQ(absorbed_variance(trend, g), 0.0);
}

}  // namespace
}  // namespace vbnoise
