#include "vbnoise/surface_trend.hpp"

#include <array>
#include <optional>
#include <utility>

namespace vbnoise {

namespace {

constexpr double kMinPivot = 1e-9;
/// The sextic's pivots at least this fraction of the largest (at 1e-7 the blade's vertices
/// read set D's Pearson 0.71 instead of 0.77; 1e-6 and 1e-4 read the same as 1e-5).
constexpr double kMinSexticPivot = 1e-5;
constexpr int kDegree = 6;                                 // of the highest trend
constexpr int kTerms = (kDegree + 1) * (kDegree + 2) / 2;  // 28
static_assert(kTerms == kMaxTrendTerms);
constexpr int kQuarticTerms = 15;
constexpr int kQuadricTerms = 6;
constexpr int kMoments = (2 * kDegree + 1) * (2 * kDegree + 2) / 2;  // u^a v^b, a + b <= 12

/// Index of u^a v^b among the monomials ordered by degree, then by falling power of u:
/// 1, u, v, u^2, u v, v^2, u^3, ... The first 6, 15 and 28 are the quadric's, the quartic's and
/// the sextic's terms.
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

/// u^k and v^k for k = 0 .. `Powers` - 1.
template <int Powers>
void powers(double u, double v, std::array<double, Powers>& up, std::array<double, Powers>& vp) {
  up[0] = vp[0] = 1.0;
  for (int k = 1; k < Powers; ++k) {
    up[k] = up[k - 1] * u;
    vp[k] = vp[k - 1] * v;
  }
}

/// Sums over the points of u^a v^b (a + b <= 12) and z u^a v^b (a + b <= 6): every entry of the
/// three trends' normal equations, from 91 + 28 sums a point instead of the 406 + 28 products
/// of the sextic's outer product.
struct Moments {
  std::array<double, kMoments> power{};
  std::array<double, kTerms> height{};
};

Moments moments(std::span<const Eigen::Vector3d> points, double r) {
  Moments m;
  for (const Eigen::Vector3d& p : points) {
    std::array<double, 2 * kDegree + 1> up, vp;
    powers<2 * kDegree + 1>(p.x() / r, p.y() / r, up, vp);
    for (int n = 0; n <= 2 * kDegree; ++n) {
      for (int b = 0; b <= n; ++b) m.power[monomial(n - b, b)] += up[n - b] * vp[b];
    }
    for (int n = 0; n <= kDegree; ++n) {
      for (int b = 0; b <= n; ++b) m.height[monomial(n - b, b)] += p.z() * up[n - b] * vp[b];
    }
  }
  return m;
}

/// The normal equations of the first `terms` terms.
SurfaceTrend::Normal normal_matrix(const Moments& m, int terms) {
  SurfaceTrend::Normal normal(terms, terms);
  for (int i = 0; i < terms; ++i) {
    for (int j = 0; j < terms; ++j) {
      normal(i, j) = m.power[monomial(kExponents[i][0] + kExponents[j][0],
                                      kExponents[i][1] + kExponents[j][1])];
    }
  }
  return normal;
}

using Coefficients = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kTerms, 1>;

/// A trend of the first `terms` terms: its factored normal equations and coefficients.
struct Fit {
  Eigen::LDLT<SurfaceTrend::Normal> normal;
  Coefficients c;
};

/// The least-squares fit of the first `terms` terms, or none when a pivot falls below
/// `min_pivot` of the largest.
std::optional<Fit> solve(const Moments& m, int terms, double min_pivot) {
  Fit fit{Eigen::LDLT<SurfaceTrend::Normal>(normal_matrix(m, terms)), {}};
  const auto pivots = fit.normal.vectorD().cwiseAbs();
  if (fit.normal.info() != Eigen::Success || !(pivots.minCoeff() > min_pivot * pivots.maxCoeff())) {
    return std::nullopt;
  }
  fit.c = fit.normal.solve(Eigen::Map<const Coefficients>(m.height.data(), terms));
  return fit;
}

/// The first `terms` terms at (u, v), in b[0 .. terms). Plain arrays: this runs for every
/// candidate of every prediction, where Eigen's dynamic sizes cost more than the arithmetic.
void terms_at(double u, double v, int terms, std::array<double, kTerms>& b) {
  std::array<double, kDegree + 1> up, vp;
  powers<kDegree + 1>(u, v, up, vp);
  for (int i = 0; i < terms; ++i) b[i] = up[kExponents[i][0]] * vp[kExponents[i][1]];
}

}  // namespace

SurfaceTrend surface_trend(std::span<const Eigen::Vector3d> points, double r) {
  const Moments m = moments(points, r);
  const auto quadric = solve(m, kQuadricTerms, kMinPivot);
  if (!quadric) return {};
  auto height = solve(m, kTerms, kMinSexticPivot);
  if (!height) height = solve(m, kQuarticTerms, kMinPivot);
  if (!height) height = quadric;
  // Q = q0 + q1 u + q2 v + q3 u^2 + q4 u v + q5 v^2.
  const Coefficients& q = quadric->c;
  SurfaceTrend trend;
  trend.degree = height->c.size() == kTerms ? 6 : height->c.size() == kQuarticTerms ? 4 : 2;
  trend.r = r;
  trend.normal = height->normal;
  trend.height.reserve(points.size());
  trend.slope_squared.reserve(points.size());
  const int terms = static_cast<int>(height->c.size());
  std::array<double, kTerms> b;
  for (const Eigen::Vector3d& p : points) {
    const double u = p.x() / r, v = p.y() / r;
    terms_at(u, v, terms, b);
    double value = 0.0;
    for (int i = 0; i < terms; ++i) value += b[i] * height->c(i);
    trend.height.push_back(value);
    const double du = (q(1) + 2.0 * q(3) * u + q(4) * v) / r;
    const double dv = (q(2) + q(4) * u + 2.0 * q(5) * v) / r;
    trend.slope_squared.push_back(du * du + dv * dv);
  }
  return trend;
}

void add_trend_terms(const SurfaceTrend& trend, const Eigen::Vector3d& point, double c,
                     TrendTerms& g) {
  if (trend.degree == 0) return;
  const int terms = static_cast<int>(trend.normal.rows());
  std::array<double, kTerms> b;
  terms_at(point.x() / trend.r, point.y() / trend.r, terms, b);
  for (int i = 0; i < terms; ++i) g[i] += c * b[i];
}

double absorbed_variance(const SurfaceTrend& trend, TrendTerms g) {
  if (trend.degree == 0) return 0.0;
  const int terms = static_cast<int>(trend.normal.rows());
  // g^T (P^T L D L^T P)^-1 g = |D^-1/2 L^-1 P g|^2: one triangular solve, not the two of solve().
  const auto& transpositions = trend.normal.transpositionsP();
  for (int i = 0; i < terms; ++i) std::swap(g[i], g[transpositions.indices()(i)]);
  const auto& factor = trend.normal.matrixLDLT();  // L below the diagonal, unit diagonal
  const auto& d = trend.normal.vectorD();
  double share = 0.0;
  for (int i = 0; i < terms; ++i) {
    for (int j = 0; j < i; ++j) g[i] -= factor(i, j) * g[j];
    share += g[i] * g[i] / d(i);
  }
  return share;
}

}  // namespace vbnoise
