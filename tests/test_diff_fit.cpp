#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "vbnoise/diff_fit.hpp"

namespace vbnoise {
namespace {

using Points = std::vector<Eigen::Vector3d>;

/// `count` points uniform on [-1, 1]^2 with z = height(x, y) + N(0, sigma^2) along z.
template <class Height>
Points height_field(int count, double sigma, std::uint64_t seed, Height height) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Points points;
  for (int i = 0; i < count; ++i) {
    const double x = uniform(rng), y = uniform(rng);
    points.emplace_back(x, y, height(x, y) + sigma * gauss(rng));
  }
  return points;
}

/// Mean of fit_differences' sigma over `seeds` noisy copies of one surface.
template <class Height>
double mean_sigma(double sigma, int seeds, Height height, const DiffOptions& options = {}) {
  double sum = 0.0;
  for (int seed = 0; seed < seeds; ++seed) {
    const DiffFit fit = fit_differences(height_field(130, sigma, 100 + seed, height), 1.0, options);
    EXPECT_EQ(fit.status, FitStatus::ok);
    sum += fit.sigma;
  }
  return sum / seeds;
}

TEST(DiffFit, NoisyPlaneGivesTheNoise) {
  const auto flat = [](double, double) { return 0.0; };
  for (double sigma : {0.001, 0.01, 0.1}) {
    EXPECT_NEAR(mean_sigma(sigma, 40, flat) / sigma, 1.0, 0.03) << sigma;
  }
}

TEST(DiffFit, WithoutTrimmingOrTrendTheMeanIsStillUnbiased) {
  DiffOptions plain;
  plain.trim = 0.0;
  plain.detrend = false;
  const auto flat = [](double, double) { return 0.0; };
  EXPECT_NEAR(mean_sigma(0.01, 40, flat, plain) / 0.01, 1.0, 0.03);
}

TEST(DiffFit, DetrendedPseudoResidualsCarryTheirWholeNoise) {
  // The trend is fitted to the noisy heights, so it takes a share of each prediction error's
  // noise, largest near the square's edges; the detrended pseudo-residuals divide by what is
  // left of it. Over 4000 noise draws on one layout, the edge members' mean detrended
  // pseudo-residual matches their raw one (both carry the same tilt factor); without the
  // share it read 18% lower (0.82; 2% with the quartic trend of before).
  const Points layout = height_field(130, 0.0, 7, [](double, double) { return 0.0; });
  std::vector<int> edge;
  for (int i = 0; i < static_cast<int>(layout.size()); ++i) {
    if (layout[i].head<2>().cwiseAbs().maxCoeff() > 0.9) edge.push_back(i);
  }
  ASSERT_GT(edge.size(), 20u);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0.0, 0.05);
  double raw = 0.0, detrended = 0.0;
  std::vector<MemberResiduals> out(edge.size());
  for (int draw = 0; draw < 4000; ++draw) {
    Points noisy = layout;
    for (Eigen::Vector3d& p : noisy) p.z() = gauss(rng);
    predict_members(noisy, 1.0, DiffOptions{}, edge, {}, out);
    for (const MemberResiduals& e : out) {
      raw += e.raw;
      detrended += e.detrended;
    }
  }
  EXPECT_NEAR(detrended / raw, 1.0, 0.01);
}

TEST(DiffFit, SmallNeighbourhoodsOfACurvedPatchAreNotReadLow) {
  // With 30 or 40 points the trend has nearly as many terms as there are points and takes much
  // of their noise: the detrended pseudo-residuals divide by what it leaves. Without that
  // (a quartic trend, no share) this read 0.75 and 0.85 of the noise; now 0.96 and 1.07.
  const auto bowl = [](double x, double) { return 0.3 * x * x; };
  for (int count : {30, 40}) {
    double sum = 0.0;
    for (int seed = 0; seed < 200; ++seed) {
      const DiffFit fit = fit_differences(height_field(count, 0.01, 500 + seed, bowl), 1.0);
      ASSERT_EQ(fit.status, FitStatus::ok);
      sum += fit.sigma;
    }
    EXPECT_NEAR(sum / 200 / 0.01, 1.0, 0.1) << count << " points";
  }
}

TEST(DiffFit, CurvatureAtTheScaleOfTheRadiusIsNotReadAsNoise) {
  // The paper's wavy surface: the shape a plane or a quadric over r reads as noise.
  const auto wavy = [](double x, double y) { return 0.3 * std::sin(3.0 * x) * std::cos(2.0 * y); };
  const Points clean = height_field(130, 0.0, 3, wavy);
  const DiffFit fit = fit_differences(clean, 1.0);
  ASSERT_EQ(fit.status, FitStatus::ok);
  EXPECT_LT(fit.sigma, 0.03) << "no noise: what is read is shape (the amplitude is 0.3)";
  // Relief this strong over a few spacings (130 points on the square) still shows a little.
  EXPECT_NEAR(mean_sigma(0.05, 40, wavy) / 0.05, 1.0, 0.12);
}

TEST(DiffFit, QuadricTrendRemovesTheCurvatureOfASphereCap) {
  const auto cap = [](double x, double y) { return std::sqrt(9.0 - x * x - y * y) - 3.0; };
  const Points clean = height_field(130, 0.0, 4, cap);
  DiffOptions raw;
  raw.detrend = false;
  const double with_trend = fit_differences(clean, 1.0).sigma;
  const double without = fit_differences(clean, 1.0, raw).sigma;
  EXPECT_GT(without, 1e-3) << "plane differences read the curvature";
  EXPECT_LT(with_trend, 0.1 * without);
}

TEST(DiffFit, NoiseAlongTheNormalOfATiltedPlaneIsMeasuredAlongTheNormal) {
  // z = x tan(30 deg): vertical residuals are 1 / cos(30 deg) = 1.155 times the normal noise.
  const double slope = std::tan(M_PI / 6.0), sigma = 0.01;
  double sum = 0.0;
  constexpr int kSeeds = 40;
  for (int seed = 0; seed < kSeeds; ++seed) {
    Points points = height_field(130, 0.0, 200 + seed, [&](double x, double) { return slope * x; });
    std::mt19937_64 rng(300 + seed);
    std::normal_distribution<double> gauss(0.0, sigma);
    const Eigen::Vector3d normal = Eigen::Vector3d(-slope, 0.0, 1.0).normalized();
    for (Eigen::Vector3d& p : points) p += gauss(rng) * normal;
    sum += fit_differences(points, 1.0).sigma / kSeeds;
  }
  EXPECT_NEAR(sum / sigma, 1.0, 0.03);
}

TEST(DiffFit, TrimmingKeepsAFewWildPointsFromDraggingSigmaUp) {
  Points points = height_field(130, 0.01, 5, [](double, double) { return 0.0; });
  for (int i = 0; i < 6; ++i) points[i * 20].z() += 0.5;  // 50 sigma off the surface
  DiffOptions untrimmed;
  untrimmed.trim = 0.0;
  EXPECT_GT(fit_differences(points, 1.0, untrimmed).sigma, 0.05);
  EXPECT_NEAR(fit_differences(points, 1.0).sigma / 0.01, 1.0, 0.2);
}

TEST(DiffFit, ScaleAndQuadricDegreeAgree) {
  const Points points = height_field(130, 0.01, 6, [](double x, double) { return 0.2 * x * x; });
  Points scaled = points;
  for (Eigen::Vector3d& p : scaled) p *= 1000.0;
  EXPECT_NEAR(fit_differences(scaled, 1000.0).sigma / fit_differences(points, 1.0).sigma, 1000.0,
              1e-6);
  DiffOptions quadric;
  quadric.degree = 2;
  quadric.neighbours = 20;
  EXPECT_NEAR(fit_differences(points, 1.0, quadric).sigma / 0.01, 1.0, 0.25);
}

TEST(DiffFit, DegenerateInputGivesAStatusAndNaN) {
  const Points few = height_field(10, 0.01, 7, [](double, double) { return 0.0; });
  EXPECT_EQ(fit_differences(few, 1.0).status, FitStatus::too_few_points);
  const Points enough = height_field(130, 0.01, 8, [](double, double) { return 0.0; });
  EXPECT_EQ(fit_differences(enough, 0.0).status, FitStatus::invalid_radius);
  EXPECT_EQ(fit_differences(enough, NAN).status, FitStatus::invalid_radius);
  Points bad = enough;
  bad[4].z() = INFINITY;
  EXPECT_EQ(fit_differences(bad, 1.0).status, FitStatus::non_finite_input);
  Points line;
  for (int i = 0; i < 50; ++i) line.emplace_back(i * 0.02 - 0.5, 0.0, 0.001 * (i % 3));
  const DiffFit collinear = fit_differences(line, 1.0);
  EXPECT_EQ(collinear.status, FitStatus::degenerate_footprint);
  EXPECT_TRUE(std::isnan(collinear.sigma));
  const Points flat = height_field(130, 0.0, 9, [](double, double) { return 0.25; });
  const DiffFit zero = fit_differences(flat, 1.0);
  EXPECT_EQ(zero.status, FitStatus::ok);
  EXPECT_EQ(zero.sigma, 0.0);
}

TEST(DiffFit, RowsFarApartStillGiveAnArealFootprint) {
  // Scan-line sampling: rows 0.2 apart, points 0.02 apart along them. The ten nearest points
  // of a row are collinear; the prediction takes more until they span an area.
  std::mt19937_64 rng(10);
  std::normal_distribution<double> gauss(0.0, 0.01);
  Points rows;
  for (int row = -5; row <= 5; ++row) {
    for (int i = -50; i <= 50; ++i) rows.emplace_back(i * 0.02, row * 0.2, gauss(rng));
  }
  const DiffFit fit = fit_differences(rows, 1.0);
  ASSERT_EQ(fit.status, FitStatus::ok);
  EXPECT_GT(fit.residuals, static_cast<int>(rows.size()) / 2);
  EXPECT_NEAR(fit.sigma / 0.01, 1.0, 0.1);
}

}  // namespace
}  // namespace vbnoise
