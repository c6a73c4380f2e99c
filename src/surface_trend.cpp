#include "vbnoise/surface_trend.hpp"

#include <Eigen/Cholesky>

#include <array>
#include <optional>

namespace vbnoise {

namespace {

constexpr double kMinPivot = 1e-9;
constexpr int kDegree = 4;                                 // of the height trend
constexpr int kTerms = (kDegree + 1) * (kDegree + 2) / 2;  // 15
constexpr int kQuadricTerms = 6;
constexpr int kMoments = (2 * kDegree + 1) * (2 * kDegree + 2) / 2;  // u^a v^b, a + b <= 8

/// Index of u^a v^b among the monomials ordered by degree, then by falling power of u:
/// 1, u, v, u^2, u v, v^2, u^3, ...
constexpr int monomial(int a, int b) {
  const int n = a + b;
  return n * (n + 1) / 2 + b;
}

/// Exponents (a, b) of the terms, in monomial() order.
constexpr std::array<std::array<int, 2>, kTerms> kExponents = [] {
  std::array<std::array<int, 2>, kTerms> exponents{};
  for (int n = 0; n <= kDegree; ++n) {
    for (int b = 0; b <= n; ++b) exponents[monomial(n - b, b)] = {n - b, b};
  }
  return exponents;
}();

/// Sums over the points of u^a v^b (a + b <= 8) and z u^a v^b (a + b <= 4): every entry of the
/// quartic's and the quadric's normal equations, from 45 + 15 sums a point instead of the 120
/// + 15 products of the quartic's outer product.
struct Moments {
  std::array<double, kMoments> power{};
  std::array<double, kTerms> height{};
};

Moments moments(std::span<const Eigen::Vector3d> points, double r) {
  Moments m;
  for (const Eigen::Vector3d& p : points) {
    std::array<double, 2 * kDegree + 1> up, vp;
    up[0] = vp[0] = 1.0;
    for (int k = 1; k <= 2 * kDegree; ++k) {
      up[k] = up[k - 1] * (p.x() / r);
      vp[k] = vp[k - 1] * (p.y() / r);
    }
    for (int n = 0; n <= 2 * kDegree; ++n) {
      for (int b = 0; b <= n; ++b) m.power[monomial(n - b, b)] += up[n - b] * vp[b];
    }
    for (int n = 0; n <= kDegree; ++n) {
      for (int b = 0; b <= n; ++b) m.height[monomial(n - b, b)] += p.z() * up[n - b] * vp[b];
    }
  }
  return m;
}

/// The least-squares coefficients of the first `Terms` terms, or none when ill-posed.
template <int Terms>
std::optional<Eigen::Matrix<double, Terms, 1>> solve(const Moments& m) {
  Eigen::Matrix<double, Terms, Terms> normal;
  Eigen::Matrix<double, Terms, 1> rhs;
  for (int i = 0; i < Terms; ++i) {
    for (int j = 0; j < Terms; ++j) {
      normal(i, j) = m.power[monomial(kExponents[i][0] + kExponents[j][0],
                                      kExponents[i][1] + kExponents[j][1])];
    }
    rhs(i) = m.height[i];
  }
  const Eigen::LDLT<Eigen::Matrix<double, Terms, Terms>> solver(normal);
  const auto pivots = solver.vectorD().cwiseAbs();
  if (solver.info() != Eigen::Success || !(pivots.minCoeff() > kMinPivot * pivots.maxCoeff())) {
    return std::nullopt;
  }
  return solver.solve(rhs);
}

/// sum_i c_i u^a_i v^b_i over the first `Terms` terms.
template <int Terms>
double evaluate(const Eigen::Matrix<double, Terms, 1>& c, double u, double v) {
  std::array<double, kDegree + 1> up, vp;
  up[0] = vp[0] = 1.0;
  for (int k = 1; k <= kDegree; ++k) {
    up[k] = up[k - 1] * u;
    vp[k] = vp[k - 1] * v;
  }
  double value = 0.0;
  for (int i = 0; i < Terms; ++i) value += c(i) * up[kExponents[i][0]] * vp[kExponents[i][1]];
  return value;
}

}  // namespace

SurfaceTrend surface_trend(std::span<const Eigen::Vector3d> points, double r) {
  const Moments m = moments(points, r);
  const auto quadric = solve<kQuadricTerms>(m);
  if (!quadric) return {};
  const auto quartic = solve<kTerms>(m);
  // Q = q0 + q1 u + q2 v + q3 u^2 + q4 u v + q5 v^2.
  const Eigen::Matrix<double, kQuadricTerms, 1>& q = *quadric;
  SurfaceTrend trend;
  trend.height.reserve(points.size());
  trend.slope_squared.reserve(points.size());
  for (const Eigen::Vector3d& p : points) {
    const double u = p.x() / r, v = p.y() / r;
    trend.height.push_back(quartic ? evaluate<kTerms>(*quartic, u, v)
                                   : evaluate<kQuadricTerms>(q, u, v));
    const double du = (q(1) + 2.0 * q(3) * u + q(4) * v) / r;
    const double dv = (q(2) + q(4) * u + 2.0 * q(5) * v) / r;
    trend.slope_squared.push_back(du * du + dv * dv);
  }
  return trend;
}

}  // namespace vbnoise
