// Tiles with halos: for diff and the peers, a tiled run equals the untiled one bit for bit,
// whatever the tiling, the first halo and the threads; vb changes near tile borders (measured).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "test_support.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/tile_fits.hpp"
#include "vbnoise/tiling.hpp"

namespace vbnoise {
namespace {

using Points = std::vector<Eigen::Vector3d>;

/// A unit sphere with noise that varies over it, a far sparse cluster (whose neighbourhoods
/// reach far), and a block of duplicates; shuffled, so that input order is not spatial.
Points scene(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Points points;
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d n(gauss(rng), gauss(rng), gauss(rng));
    n.normalize();
    const double sigma = 0.002 + 0.004 * (0.5 + 0.5 * n.z());
    points.push_back(n * (1.0 + sigma * gauss(rng)));
  }
  for (int i = 0; i < 40; ++i) {
    points.push_back(Eigen::Vector3d(1.8, 1.8, 1.8) +
                     0.05 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)));
  }
  points.insert(points.end(), 3, points[7]);
  std::shuffle(points.begin(), points.end(), rng);
  return points;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  // memcmp of an empty vector's null data() is undefined, so sizes first.
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

bool same_records(const std::vector<FitRecord>& a, const std::vector<FitRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t j = 0; j < a.size(); ++j) {
    if (a[j].centre != b[j].centre || a[j].point_count != b[j].point_count ||
        std::memcmp(&a[j].sigma, &b[j].sigma, sizeof(double)) != 0 ||
        std::memcmp(&a[j].radius, &b[j].radius, sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

class TiledMethod : public ::testing::TestWithParam<NoiseMethod> {};

TEST_P(TiledMethod, EqualsTheUntiledRunBitForBit) {
  const Points points = scene(12000, 3);
  EstimateOptions options;
  options.method = GetParam();
  const NoiseEstimate whole = estimate_noise(points, {}, options);
  for (double size : {0.5, 0.37}) {
    for (int threads : {1, 2}) {
      options.threads = threads;
      TileOptions tiles;
      tiles.tile_size = size;
      TilingReport report;
      const NoiseEstimate tiled = estimate_noise_tiled(points, {}, options, tiles, &report);
      std::printf("%s: tile %.3f, %zu tiles, %zu halos widened, widest %.3f, largest %zu\n",
                  std::string(to_string(GetParam())).c_str(), report.tile_size, report.tiles,
                  report.widened, report.widest_halo, report.largest_tile);
      EXPECT_GE(report.tiles, 8u);
      EXPECT_TRUE(same_bits(tiled.sigma, whole.sigma)) << "tile " << size << " threads " << threads;
      EXPECT_TRUE(same_bits(tiled.coverage, whole.coverage));
      EXPECT_TRUE(same_records(tiled.fits, whole.fits));
      EXPECT_EQ(tiled.without_estimate, whole.without_estimate);
      EXPECT_EQ(tiled.mean_spacing, whole.mean_spacing);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Local, TiledMethod,
                         ::testing::Values(NoiseMethod::diff, NoiseMethod::jet4,
                                           NoiseMethod::plane),
                         [](const auto& info) { return std::string(to_string(info.param)); });

/// Tiles of 0.5 and 0.37 give `whole` (the untiled run of `points` with `options`) bit for bit:
/// sigma, coverage and the fit records.
void expect_tilings_equal(const Points& points, const EstimateOptions& options,
                          const NoiseEstimate& whole) {
  for (double size : {0.5, 0.37}) {
    TileOptions tiles;
    tiles.tile_size = size;
    const NoiseEstimate tiled = estimate_noise_tiled(points, {}, options, tiles);
    EXPECT_TRUE(same_bits(tiled.sigma, whole.sigma)) << "tile " << size;
    EXPECT_TRUE(same_bits(tiled.coverage, whole.coverage)) << "tile " << size;
    EXPECT_TRUE(same_records(tiled.fits, whole.fits)) << "tile " << size;
  }
}

/// `points` with every 1/share-th point replaced by an outlier uniform in the sphere's box, as
/// `perturb --outliers` makes them.
Points with_outliers(Points points, double share, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> box(-1.05, 1.05);
  const auto step = static_cast<std::size_t>(std::lround(1.0 / share));
  for (std::size_t i = 0; i < points.size(); i += step) {
    points[i] = Eigen::Vector3d(box(rng), box(rng), box(rng));
  }
  return points;
}

// A fit centred on an outlier reaches far for its k neighbours, and diff scales its bell down
// at each member by the member's own home fit's radius (wide_fit_factor), which a tile knows
// for its own points only: the result must still not depend on the tiling.
TEST(Tiling, OutliersInTheBoxEqualTheUntiledRunBitForBit) {
  const Points points = with_outliers(scene(12000, 5), 0.03, 9);
  EstimateOptions options;  // diff
  const NoiseEstimate whole = estimate_noise(points, {}, options);
  std::vector<double> radii;
  for (const FitRecord& fit : whole.fits) radii.push_back(fit.radius);
  std::sort(radii.begin(), radii.end());
  const double median = radii[radii.size() / 2];
  const auto wide =
      std::count_if(radii.begin(), radii.end(), [&](double r) { return r > 2.5 * median; });
  std::printf("%zu fits, median r %.4f, %td wider than 2.5 times it\n", radii.size(), median, wide);
  EXPECT_GT(wide, 10) << "no fit wide enough for wide_fit_factor to scale it";
  expect_tilings_equal(points, options, whole);
}

// A thin shell whose walls the split parts (diff's sheet_split): the split reads only the
// fit's own members, so it is the same in every tile.
TEST(Tiling, AThinShellsSplitWallsEqualTheUntiledRunBitForBit) {
  const Points points = test::two_walled_sphere(3000, 0.1, 0.014, 0.01, 41);
  EstimateOptions options;  // diff
  const NoiseEstimate whole = estimate_noise(points, {}, options);
  EstimateOptions joined = options;
  joined.diff.sheet_split = 0.0;
  EXPECT_FALSE(same_bits(estimate_noise(points, {}, joined).sigma, whole.sigma))
      << "no fit was split: the test would not see the split";
  expect_tilings_equal(points, options, whole);
}

TEST(Tiling, WideFitFactorScalesByTheSquareOfTheReachBeyondTwiceTheHomeFit) {
  EXPECT_EQ(wide_fit_factor(1.0, 1.0), 1.0);
  EXPECT_EQ(wide_fit_factor(2.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(wide_fit_factor(4.0, 1.0), 0.25);
  EXPECT_DOUBLE_EQ(wide_fit_factor(6.0, 1.5), 0.25);  // scale-free
  EXPECT_EQ(wide_fit_factor(8.0, 0.0), 1.0);          // no home fit known: the bell alone
}

TEST(Tiling, GivenNormalsTooEqualTheUntiledRun) {
  const Points points = scene(12000, 7);
  Points normals;
  for (const Eigen::Vector3d& p : points) normals.push_back(p.normalized());
  const NoiseEstimate whole = estimate_noise(points, normals);
  ASSERT_TRUE(whole.normals_given);
  TileOptions tiles;
  tiles.tile_size = 0.5;
  const NoiseEstimate tiled = estimate_noise_tiled(points, normals, {}, tiles);
  EXPECT_TRUE(same_bits(tiled.sigma, whole.sigma));
  EXPECT_TRUE(same_records(tiled.fits, whole.fits));
}

TEST(Tiling, ANarrowFirstHaloIsWidenedUntilExact) {
  const Points points = scene(8000, 4);
  const NoiseEstimate whole = estimate_noise(points, {});
  TileOptions tiles;
  tiles.tile_size = 0.5;
  tiles.halo = 0.01;  // far below a neighbourhood's reach
  TilingReport report;
  const NoiseEstimate tiled = estimate_noise_tiled(points, {}, {}, tiles, &report);
  EXPECT_GT(report.widened, 0u);
  EXPECT_TRUE(same_bits(tiled.sigma, whole.sigma));
}

TEST(Tiling, AutoMakesOneTileOfASmallCloud) {
  const Points points = scene(3000, 5);
  TileOptions tiles;  // auto: 2e6 points per tile
  TilingReport report;
  const NoiseEstimate tiled = estimate_noise_tiled(points, {}, {}, tiles, &report);
  EXPECT_EQ(report.tiles, 1u);
  EXPECT_TRUE(same_bits(tiled.sigma, estimate_noise(points, {}).sigma));
}

TEST(Tiling, VbChangesOnlyNearTileBorders) {
  // The paper's sweeps run per tile (centres are chosen in input order within a core), so a
  // point near a border may get other fits than in the untiled run. Measured, not exact.
  const Points points = scene(12000, 6);
  EstimateOptions options;
  options.method = NoiseMethod::vb;
  const NoiseEstimate whole = estimate_noise(points, {}, options);
  TileOptions tiles;
  tiles.tile_size = 1.0;
  TilingReport report;
  const NoiseEstimate tiled = estimate_noise_tiled(points, {}, options, tiles, &report);
  ASSERT_GE(report.tiles, 8u);
  // Distance of each point to the faces of its tile's core.
  Eigen::Vector3d lo = points.front(), hi = lo;
  for (const Eigen::Vector3d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const GlobalFrame frame = global_frame(lo, hi, points.size(), options.k);
  const TileGrid grid = tile_grid(frame, tiles, options.k);
  std::vector<double> near, far;
  const double r = 0.1;  // about the k = 100 radius of the 12000-point unit sphere
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(whole.sigma[i]) || !std::isfinite(tiled.sigma[i])) continue;
    const Eigen::Vector3d p = points[i] - frame.middle;
    const Box core = grid.core(grid.tile_of(p));
    const double border = std::min((p - core.lo).minCoeff(), (core.hi - p).minCoeff());
    const double change = std::abs(tiled.sigma[i] / whole.sigma[i] - 1.0);
    (border < r ? near : far).push_back(change);
  }
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const auto largest = [](const std::vector<double>& v) {
    return *std::max_element(v.begin(), v.end());
  };
  std::printf(
      "vb, %zu tiles: within r of a border (%zu points) median change %.4f, max %.4f;"
      " farther (%zu) median %.4f, max %.4f\n",
      report.tiles, near.size(), median(near), largest(near), far.size(), median(far),
      largest(far));
  EXPECT_LT(median(near), 0.1);
  EXPECT_LT(median(far), 0.02);
}

}  // namespace
}  // namespace vbnoise
