#include <gtest/gtest.h>

#include <random>
#include <set>

#include "vbnoise/bspline_basis.hpp"

namespace vbnoise {
namespace {

TEST(BsplineBasis, WeightsArePartitionOfUnityAndNonNegative) {
  for (int step = 0; step <= 1000; ++step) {
    const double u = step / 1000.0;
    const auto w = cubic_bspline_weights(u);
    EXPECT_NEAR(w[0] + w[1] + w[2] + w[3], 1.0, 1e-15) << "u = " << u;
    for (double value : w) EXPECT_GE(value, 0.0) << "u = " << u;
  }
}

TEST(BsplineBasis, KnownValuesAtKnots) {
  const auto at0 = cubic_bspline_weights(0.0);
  EXPECT_DOUBLE_EQ(at0[0], 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(at0[1], 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(at0[2], 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(at0[3], 0.0);
  const auto at1 = cubic_bspline_weights(1.0);
  EXPECT_DOUBLE_EQ(at1[0], 0.0);
  EXPECT_DOUBLE_EQ(at1[3], 1.0 / 6.0);
}

TEST(BsplineBasis, ContinuousAcrossKnots) {
  // The value of a fixed lattice function must not jump where the span changes.
  const int m = 7;
  const double r = 2.0;
  const int spans = m - 3;
  for (int knot = 1; knot < spans; ++knot) {
    const double x = -r + 2.0 * r * knot / spans;
    std::vector<double> w(m * m);
    for (int i = 0; i < m * m; ++i) w[i] = std::sin(1.3 * i);
    const double left = evaluate_spline(w.data(), std::nextafter(x, -10.0), 0.3, r, m);
    const double right = evaluate_spline(w.data(), std::nextafter(x, 10.0), 0.3, r, m);
    EXPECT_NEAR(left, right, 1e-12);
  }
}

TEST(BsplineBasis, RowIsPartitionOfUnityOnTheClosedDomain) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const double r = 1.5;
  for (int m = 4; m <= 10; ++m) {
    std::vector<std::pair<double, double>> samples = {{-r, -r},   {r, r},   {-r, r},  {r, -r},
                                                      {0.0, 0.0}, {r, 0.0}, {0.0, -r}};
    for (int i = 0; i < 200; ++i) samples.emplace_back(r * uniform(rng), r * uniform(rng));
    for (const auto& [x, y] : samples) {
      const BasisRow row = basis_row(x, y, r, m);
      double sum = 0.0;
      std::set<int> indices;
      for (const BasisTerm& term : row) {
        EXPECT_GE(term.weight, 0.0);
        EXPECT_GE(term.index, 0);
        EXPECT_LT(term.index, m * m);
        indices.insert(term.index);
        sum += term.weight;
      }
      EXPECT_EQ(indices.size(), 16u) << "16 distinct coefficients at " << x << ", " << y;
      EXPECT_NEAR(sum, 1.0, 1e-14) << "m = " << m << " at " << x << ", " << y;
    }
  }
}

TEST(BsplineBasis, EdgesBelongToTheOuterSpans) {
  const SpanCoordinate right = span_coordinate(1.0, 1.0, 3);
  EXPECT_EQ(right.span, 2);
  EXPECT_DOUBLE_EQ(right.u, 1.0);
  const SpanCoordinate left = span_coordinate(-1.0, 1.0, 3);
  EXPECT_EQ(left.span, 0);
  EXPECT_DOUBLE_EQ(left.u, 0.0);
  // The last coefficient of the lattice is reached only at the right edge.
  const BasisRow row = basis_row(1.0, 1.0, 1.0, 6);
  int last_index_weight_count = 0;
  for (const BasisTerm& term : row) {
    if (term.index == 35) {
      EXPECT_NEAR(term.weight, 1.0 / 36.0, 1e-15);
      ++last_index_weight_count;
    }
  }
  EXPECT_EQ(last_index_weight_count, 1);
}

TEST(BsplineBasis, FlatIndexIsLPlusMTimesK) {
  // Eq. 7: w[l + m*k]; x selects l, y selects k.
  const int m = 5;
  const BasisRow row = basis_row(-1.0, 1.0, 1.0, m);  // x at left edge, y at the top edge
  for (const BasisTerm& term : row) {
    const int l = term.index % m;
    const int k = term.index / m;
    EXPECT_LE(l, 3);
    EXPECT_GE(k, 1);
  }
}

}  // namespace
}  // namespace vbnoise
