// Geometry a surface-noise estimator can meet in the field, through estimate_noise (k = 100,
// the defaults): all points on a line, two clusters far apart, a single dense blob, densities
// that differ by 1,000x, a block of duplicates. Each test states what vbnoise does; none may
// crash, hang or return a negative or infinite sigma.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "vbnoise/estimate.hpp"
#include "vbnoise/tiling.hpp"

namespace vbnoise::test {
namespace {

/// `count` points on the square [x0, x0 + side]^2 at z = 0, moved in z by Gaussian noise.
void add_noisy_square(std::vector<Eigen::Vector3d>& points, int count, double x0, double side,
                      double sigma, std::mt19937& random) {
  std::uniform_real_distribution<double> u(0.0, side);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int i = 0; i < count; ++i) points.emplace_back(x0 + u(random), u(random), noise(random));
}

/// The median of sigma over points [begin, end).
double median_sigma(const NoiseEstimate& e, std::size_t begin, std::size_t end) {
  std::vector<double> values(e.sigma.begin() + begin, e.sigma.begin() + end);
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

void expect_sane(const NoiseEstimate& e, std::size_t points) {
  ASSERT_EQ(e.sigma.size(), points);
  for (double sigma : e.sigma)
    EXPECT_TRUE(std::isnan(sigma) || (sigma >= 0 && std::isfinite(sigma)));
}

TEST(GeometryExtremes, AllPointsOnALineGetNoEstimate) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 3000; ++i) points.emplace_back(0.01 * i, 0.02 * i, 0.03 * i);
  const NoiseEstimate e = estimate_noise(points, {});
  expect_sane(e, points.size());
  // No surface to fit: every fit is degenerate, and every point is NaN, counted as such.
  EXPECT_EQ(e.without_estimate, points.size());
}

TEST(GeometryExtremes, TwoFarClustersEachKeepTheirOwnNoise) {
  std::mt19937 random(1);
  std::vector<Eigen::Vector3d> points;
  add_noisy_square(points, 3000, 0.0, 1.0, 0.002, random);
  add_noisy_square(points, 3000, 1e6, 1.0, 0.006, random);  // a million units away
  const NoiseEstimate e = estimate_noise(points, {});
  expect_sane(e, points.size());
  EXPECT_EQ(e.without_estimate, 0u);
  EXPECT_NEAR(median_sigma(e, 0, 3000) / 0.002, 1.0, 0.25);
  EXPECT_NEAR(median_sigma(e, 3000, 6000) / 0.006, 1.0, 0.25);
}

TEST(GeometryExtremes, ALoneFarPointKeepsTheSpacingAndTheSurfacesNoise) {
  // One point 1,000 units from a unit square: its nearest-neighbour distance is about the
  // box's diagonal, which once overflowed the exact sum of distances and made d negative.
  std::mt19937 random(5);
  std::vector<Eigen::Vector3d> points;
  add_noisy_square(points, 3000, 0.0, 1.0, 0.002, random);
  points.emplace_back(1000.0, 1000.0, 1000.0);
  double brute = 0.0;  // the mean nearest-neighbour distance, point by point
  for (const Eigen::Vector3d& p : points) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& q : points) {
      if (&p != &q) nearest = std::min(nearest, (p - q).squaredNorm());
    }
    brute += std::sqrt(nearest) / double(points.size());
  }
  for (NoiseMethod method : {NoiseMethod::diff, NoiseMethod::vb, NoiseMethod::plane}) {
    EstimateOptions options;
    options.method = method;
    const NoiseEstimate e = estimate_noise(points, {}, options);
    expect_sane(e, points.size());
    EXPECT_NEAR(e.mean_spacing / brute, 1.0, 1e-12) << to_string(method);
    EXPECT_NEAR(median_sigma(e, 0, 3000) / 0.002, 1.0, 0.25) << to_string(method);
  }
}

TEST(GeometryExtremes, ASingleDenseBlobIsNoiseAtTheNeighbourhoodScale) {
  std::mt19937 random(2);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 3000; ++i) points.emplace_back(gauss(random), gauss(random), gauss(random));
  const NoiseEstimate e = estimate_noise(points, {});
  expect_sane(e, points.size());
  // A volume has no surface: the estimate is the blob's thickness at the fit radius, many d.
  const double median = median_sigma(e, 0, points.size());
  EXPECT_GT(median / e.mean_spacing, 1.0);
}

TEST(GeometryExtremes, DensitiesDifferingBy1000xEachGetTheirNoise) {
  std::mt19937 random(3);
  std::vector<Eigen::Vector3d> points;
  // 1000x the density: the same count on a square of 1/1000 the area, noise scaled with the
  // spacing (0.1 of it in both parts).
  add_noisy_square(points, 3000, 0.0, 100.0, 0.18, random);
  add_noisy_square(points, 3000, 300.0, 100.0 / std::sqrt(1000.0), 0.18 / std::sqrt(1000.0),
                   random);
  const NoiseEstimate e = estimate_noise(points, {});
  expect_sane(e, points.size());
  EXPECT_NEAR(median_sigma(e, 0, 3000) / 0.18, 1.0, 0.3);
  EXPECT_NEAR(median_sigma(e, 3000, 6000) / (0.18 / std::sqrt(1000.0)), 1.0, 0.3);
}

// The block has no fit of its own (r = 0); diff's merge bell of 2.83 r gives it the sigma of the
// surface fits whose squares hold it, where there are some.
TEST(GeometryExtremes, ManyDuplicatesOfOnePointGetTheSurfacesEstimateOrNaN) {
  // 10^4 copies of one point on a noisy square (10^6 take about 13 s with 2 threads; see
  // docs/reliability.md).
  std::mt19937 random(4);
  std::vector<Eigen::Vector3d> points;
  add_noisy_square(points, 3000, 0.0, 1.0, 0.002, random);
  points.insert(points.end(), 10000, Eigen::Vector3d(0.5, 0.5, 0.0));
  const auto start = std::chrono::steady_clock::now();
  const NoiseEstimate e = estimate_noise(points, {});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  expect_sane(e, points.size());
  std::size_t estimated = 0;
  for (std::size_t i = 3000; i < points.size(); ++i) {
    if (std::isnan(e.sigma[i])) continue;
    ++estimated;
    ASSERT_NEAR(e.sigma[i] / 0.002, 1.0, 0.3) << i;
  }
  std::printf("duplicates with an estimate: %zu of 10000\n", estimated);
  EXPECT_LT(e.without_estimate, 300u + (10000u - estimated));  // the surface is estimated
  EXPECT_LT(seconds, 120.0);
}

TEST(GeometryExtremes, ExactDuplicatesOfEveryPointKeepTheSpacingAndTheNoise) {
  // A scan written twice (merged tiles, a LAS with duplicated returns): d had been 0 (the
  // summary printed sigma/d as inf), and diff read 16% low with two copies, 0 with five (a
  // point's copy predicted it exactly).
  std::mt19937 random(6);
  std::vector<Eigen::Vector3d> once;
  add_noisy_square(once, 4000, 0.0, 1.0, 0.004, random);
  const NoiseEstimate single = estimate_noise(once, {});
  const double single_median = median_sigma(single, 0, once.size());
  for (const int copies : {2, 5}) {
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3d& p : once) points.insert(points.end(), copies, p);
    const NoiseEstimate e = estimate_noise(points, {});
    expect_sane(e, points.size());
    EXPECT_NEAR(e.mean_spacing / single.mean_spacing, 1.0, 1e-12) << copies;
    const double ratio = median_sigma(e, 0, points.size()) / single_median;
    std::printf("%d copies of each point: median sigma %.4f of one copy's\n", copies, ratio);
    // Measured 0.97 and 0.79: each fit's k = 100 neighbours hold 100 / copies positions.
    EXPECT_NEAR(ratio, 1.0, copies == 2 ? 0.08 : 0.25) << copies;
    // Tiled, the same bits (d from the tiles' exact sums).
    TileOptions tiles;
    tiles.tile_size = 0.3;
    const NoiseEstimate tiled = estimate_noise_tiled(points, {}, {}, tiles);
    EXPECT_EQ(tiled.mean_spacing, e.mean_spacing) << copies;
    EXPECT_EQ(tiled.sigma, e.sigma) << copies;
  }
}

TEST(GeometryExtremes, ManyCopiesOfOnePointCountOnceAndAFarBlockKeepsTilesExact) {
  // 80 copies of one surface point had outweighed their neighbours in every fit around them
  // (the median over the square 5% off); a far block of copies (a scanner's invalid returns at
  // one position) had made a tile's d count 0 for it, so tiled and untiled d differed.
  std::mt19937 random(8);
  std::vector<Eigen::Vector3d> square;
  add_noisy_square(square, 3000, 0.0, 1.0, 0.004, random);
  const double plain = median_sigma(estimate_noise(square, {}), 0, square.size());
  std::vector<Eigen::Vector3d> copied = square;
  copied.insert(copied.end(), 200, square[0]);
  const double with_copies = median_sigma(estimate_noise(copied, {}), 0, square.size());
  EXPECT_NEAR(with_copies / plain, 1.0, 0.01);
  std::vector<Eigen::Vector3d> far = square;
  far.insert(far.end(), 150, Eigen::Vector3d(5.0, 5.0, 0.0));
  const NoiseEstimate whole = estimate_noise(far, {});
  TileOptions tiles;
  tiles.tile_size = 0.5;
  const NoiseEstimate tiled = estimate_noise_tiled(far, {}, {}, tiles);
  EXPECT_EQ(tiled.mean_spacing, whole.mean_spacing);
  EXPECT_GT(whole.mean_spacing, 0.05);  // the block's 150 points are ~7 units from the square
  ASSERT_EQ(tiled.sigma.size(), whole.sigma.size());
  for (std::size_t i = 0; i < far.size(); ++i) {  // the block has no fit: NaN in both
    if (!(std::isnan(tiled.sigma[i]) && std::isnan(whole.sigma[i]))) {
      ASSERT_EQ(tiled.sigma[i], whole.sigma[i]) << i;
    }
  }
}

}  // namespace
}  // namespace vbnoise::test
