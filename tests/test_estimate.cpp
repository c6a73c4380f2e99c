#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>

#include "test_support.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/grid_schedule.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_index.hpp"
#include "vbnoise/point_selection.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise {
namespace {

using Points = std::vector<Eigen::Vector3d>;

double mean(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

double rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / values.size());
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = mean(a), mb = mean(b);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

double mean_fit_sigma(const NoiseEstimate& estimate) {
  double sum = 0.0;
  for (const FitRecord& fit : estimate.fits) sum += fit.sigma;
  return sum / estimate.fits.size();
}

double clean_spacing(const Points& points) {
  const PointIndex index(points);
  return mean_nearest_neighbour_distance(index);
}

/// A unit sphere of `count` points with Gaussian noise of sigma[i] along the normal.
struct NoisySphere {
  Points positions;
  Points normals;
  std::vector<double> true_sigma;
  std::vector<double> displacement;
  double spacing;
};

NoisySphere noisy_sphere(int count, double lo, double hi, std::uint64_t seed) {
  const SurfaceSamples clean = sphere_samples(count, 1.0, seed);
  NoisySphere sphere{clean.positions, clean.normals, {}, {}, clean_spacing(clean.positions)};
  for (const Eigen::Vector3d& p : clean.positions) {
    // Linear in x from lo d at x = -1 to hi d at x = 1 (constant when lo == hi).
    sphere.true_sigma.push_back(sphere.spacing * (lo + (hi - lo) * (p.x() + 1.0) / 2.0));
  }
  sphere.displacement =
      displace_along_normals(sphere.positions, clean.normals, sphere.true_sigma, 0.01, seed + 1)
          .displacement;
  return sphere;
}

/// estimate_noise with the method under test.
NoiseEstimate estimate_with(NoiseMethod method, const Points& positions, const Points& normals = {},
                            EstimateOptions options = {}) {
  options.method = method;
  return estimate_noise(positions, normals, options);
}

std::string method_name(const ::testing::TestParamInfo<NoiseMethod>& info) {
  return std::string(to_string(info.param));
}

/// The median of the values whose flag is set.
double median_where(const std::vector<double>& values, const std::vector<bool>& flagged) {
  std::vector<double> kept;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (flagged[i]) kept.push_back(values[i]);
  }
  std::nth_element(kept.begin(), kept.begin() + kept.size() / 2, kept.end());
  return kept[kept.size() / 2];
}

/// The least coverage L a schedule guarantees: the paper's sweeps reach 1 everywhere; the grid
/// schedule of diff gives each point at least bell(leaf_reach r, merge_radius r) from its own
/// cell's fit.
double minimum_coverage(NoiseMethod method) {
  return method == NoiseMethod::vb
             ? 1.0
             : bell_weight(GridScheduleOptions{}.leaf_reach, DiffOptions{}.merge_radius);
}

/// The invariances and behaviours that every scheduled method (diff, vb) must have.
class Estimate : public ::testing::TestWithParam<NoiseMethod> {
 protected:
  NoiseEstimate run(const Points& positions, const Points& normals = {},
                    EstimateOptions options = {}) const {
    return estimate_with(GetParam(), positions, normals, options);
  }
};

class SphereNoise : public ::testing::TestWithParam<std::tuple<NoiseMethod, double>> {};

TEST_P(SphereNoise, MeanSigmaWithinThreePercentOfRealisedNoise) {
  const auto [method, level] = GetParam();
  const NoisySphere sphere = noisy_sphere(20000, level, level, 42);
  const double truth = rms(sphere.displacement);
  const NoiseEstimate estimate = estimate_with(method, sphere.positions);
  EXPECT_FALSE(estimate.normals_given);
  EXPECT_EQ(estimate.without_estimate, 0u);
  EXPECT_NEAR(mean(estimate.sigma) / truth, 1.0, 0.03);
  EXPECT_NEAR(mean_fit_sigma(estimate) / truth, 1.0, 0.03);
  for (double coverage : estimate.coverage) ASSERT_GE(coverage, minimum_coverage(method));
}

INSTANTIATE_TEST_SUITE_P(PaperSets, SphereNoise,
                         ::testing::Combine(::testing::Values(NoiseMethod::diff, NoiseMethod::vb),
                                            ::testing::Values(0.5, 1.0, 2.0)));

TEST_P(Estimate, RampNoiseCorrelatesWithTruth) {
  const NoisySphere sphere = noisy_sphere(20000, 0.25, 2.5, 7);
  const NoiseEstimate estimate = run(sphere.positions);
  EXPECT_GE(pearson(estimate.sigma, sphere.true_sigma), 0.9);
}

TEST_P(Estimate, BitIdenticalForAnyThreadCount) {
  const NoisySphere sphere = noisy_sphere(6000, 1.0, 1.0, 3);
  EstimateOptions options;
  options.threads = 1;
  const NoiseEstimate one = run(sphere.positions, {}, options);
  for (int threads : {2, 8}) {
    options.threads = threads;
    const NoiseEstimate many = run(sphere.positions, {}, options);
    ASSERT_EQ(many.sigma.size(), one.sigma.size());
    for (std::size_t i = 0; i < one.sigma.size(); ++i) {
      ASSERT_EQ(std::memcmp(&many.sigma[i], &one.sigma[i], sizeof(double)), 0) << i;
      if (GetParam() == NoiseMethod::vb) {
        ASSERT_EQ(std::memcmp(&many.lattice[i], &one.lattice[i], sizeof(double)), 0) << i;
      }
    }
    EXPECT_EQ(many.fits.size(), one.fits.size());
    EXPECT_EQ(many.mean_spacing, one.mean_spacing);
  }
}

double max_relative_difference(const std::vector<double>& a, const std::vector<double>& b,
                               double scale_b = 1.0) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) && std::isnan(b[i])) continue;  // no estimate in both: the same answer
    const double difference = std::abs(a[i] * scale_b - b[i]) / std::abs(b[i]);
    if (!std::isfinite(difference)) return INFINITY;  // a lone NaN or a zero must not hide
    worst = std::max(worst, difference);
  }
  return worst;
}

TEST_P(Estimate, TranslationByAMillionKeepsSigma) {
  const NoisySphere sphere = noisy_sphere(6000, 1.0, 1.0, 5);
  const NoiseEstimate reference = run(sphere.positions, {});
  Points moved = sphere.positions;
  for (Eigen::Vector3d& p : moved) p += Eigen::Vector3d(1e6, -2e6, 1e6);
  const NoiseEstimate estimate = run(moved, {});
  ASSERT_EQ(estimate.fits.size(), reference.fits.size());
  EXPECT_LT(max_relative_difference(estimate.sigma, reference.sigma), 1e-6);
}

TEST_P(Estimate, GeoreferencedLidarMatchesTheCloudMovedToTheOrigin) {
  // urban.las: airborne LiDAR with offsets near 5.5e5 and 4.2e6 and a much smaller spacing.
  const auto data = test::shared_data_dir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent: skipping the urban.las check";
  const PointCloud cloud = io::read_point_cloud(data / "points/urban.las");
  ASSERT_GT(cloud.positions.front().x(), 1e5);
  const NoiseEstimate georeferenced = run(cloud.positions, {});
  Points moved = cloud.positions;
  const Eigen::Vector3d origin = cloud.positions.front();
  for (Eigen::Vector3d& p : moved) p -= origin;
  const NoiseEstimate local = run(moved, {});
  ASSERT_EQ(georeferenced.fits.size(), local.fits.size());
  EXPECT_LT(max_relative_difference(georeferenced.sigma, local.sigma), 1e-6);
}

TEST_P(Estimate, ScalingByAThousandScalesSigma) {
  const NoisySphere sphere = noisy_sphere(6000, 1.0, 1.0, 6);
  const NoiseEstimate reference = run(sphere.positions, {});
  Points scaled = sphere.positions;
  for (Eigen::Vector3d& p : scaled) p *= 1000.0;
  const NoiseEstimate estimate = run(scaled, {});
  ASSERT_EQ(estimate.fits.size(), reference.fits.size());
  EXPECT_LT(max_relative_difference(reference.sigma, estimate.sigma, 1000.0), 1e-6);
  EXPECT_NEAR(estimate.mean_spacing / reference.mean_spacing, 1000.0, 1e-6);
}

TEST_P(Estimate, RotatingTheCloudKeepsSigma) {
  // vb: the schedule follows the input order and the in-plane axes follow the data, so a rigid
  // rotation changes nothing but round-off. diff: its centres come from an axis-aligned grid
  // (so that tiles agree), which turns with the axes, not with the cloud: other centres, the
  // same noise.
  const NoisySphere sphere = noisy_sphere(6000, 1.0, 1.0, 8);
  const NoiseEstimate reference = run(sphere.positions, {});
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
  Points rotated = sphere.positions;
  for (Eigen::Vector3d& p : rotated) p = rotation * p;
  const NoiseEstimate estimate = run(rotated, {});
  if (GetParam() == NoiseMethod::vb) {
    ASSERT_EQ(estimate.fits.size(), reference.fits.size());
    EXPECT_LT(max_relative_difference(estimate.sigma, reference.sigma), 1e-6);
    return;
  }
  EXPECT_NEAR(double(estimate.fits.size()) / reference.fits.size(), 1.0, 0.1);
  EXPECT_NEAR(mean(estimate.sigma) / mean(reference.sigma), 1.0, 0.01);
  std::vector<double> relative(sphere.positions.size());
  for (std::size_t i = 0; i < relative.size(); ++i) {
    relative[i] = std::abs(estimate.sigma[i] / reference.sigma[i] - 1.0);
  }
  std::nth_element(relative.begin(), relative.begin() + relative.size() / 2, relative.end());
  std::printf("diff, rotated sphere: median per-point change %.4f\n",
              relative[relative.size() / 2]);
  EXPECT_LT(relative[relative.size() / 2], 0.03);
}

TEST_P(Estimate, FlippingGivenNormalsChangesNothing) {
  // The sign of the normal (and with it of the second tangent axis) is a symmetry of the
  // square and of the zero-mean prior: the frame choice must not show in the result.
  const NoisySphere sphere = noisy_sphere(6000, 1.0, 1.0, 9);
  const NoiseEstimate outward = run(sphere.positions, sphere.normals);
  EXPECT_TRUE(outward.normals_given);
  Points flipped = sphere.normals;
  for (std::size_t i = 0; i < flipped.size(); i += 2) flipped[i] = -flipped[i];
  const NoiseEstimate mixed = run(sphere.positions, flipped);
  EXPECT_LT(max_relative_difference(mixed.sigma, outward.sigma), 1e-9);
}

TEST_P(Estimate, PcaIgnoresGivenNormals) {
  const NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 10);
  EstimateOptions options;
  options.normals = NormalSource::pca;
  const NoiseEstimate with = run(sphere.positions, sphere.normals, options);
  const NoiseEstimate without = run(sphere.positions, {});
  EXPECT_FALSE(with.normals_given);
  EXPECT_EQ(with.sigma, without.sigma);
}

TEST_P(Estimate, LatticeOnlyForVb) {
  const NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 18);
  const NoiseEstimate estimate = run(sphere.positions);
  EXPECT_EQ(estimate.lattice.size(), GetParam() == NoiseMethod::vb ? estimate.sigma.size() : 0u);
  for (const FitRecord& fit : estimate.fits) {
    if (fit.status == FitStatus::ok) {
      ASSERT_EQ(fit.m > 0, GetParam() == NoiseMethod::vb);
    }
  }
}

TEST_P(Estimate, TwoParallelPlanesEachReportTheirOwnNoise) {
  // Two noisy unit squares 0.5 r apart: the far sheet must not leak into a fit.
  constexpr int kPerPlane = 10000;
  constexpr double kSeparation = 0.0213;  // about 0.5 r for k = 100 at this density
  constexpr double kNoiseLow = 0.001, kNoiseHigh = 0.002;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Points points;
  for (int i = 0; i < 2 * kPerPlane; ++i) {
    const bool upper = i % 2 == 1;
    const double z = upper ? kSeparation + kNoiseHigh * gauss(rng) : kNoiseLow * gauss(rng);
    points.emplace_back(uniform(rng), uniform(rng), z);
  }
  const NoiseEstimate estimate = run(points, {});
  double mean_radius = 0.0;
  for (const FitRecord& fit : estimate.fits) mean_radius += fit.radius / estimate.fits.size();
  ASSERT_NEAR(kSeparation / mean_radius, 0.5, 0.1) << "the set-up must put the planes 0.5 r apart";

  double low = 0.0, high = 0.0;
  int low_count = 0, high_count = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    // Away from the squares' borders, where the fits see only half a neighbourhood.
    if (std::min({points[i].x(), points[i].y(), 1.0 - points[i].x(), 1.0 - points[i].y()}) < 0.1) {
      continue;
    }
    (i % 2 == 1 ? high : low) += estimate.sigma[i];
    ++(i % 2 == 1 ? high_count : low_count);
  }
  EXPECT_NEAR(low / low_count / kNoiseLow, 1.0, 0.1);
  EXPECT_NEAR(high / high_count / kNoiseHigh, 1.0, 0.1);

  // Without the sheet rule the sheets mix: the check above is not vacuous. (diff's split of a
  // sheet's heights in two groups would part them on its own.)
  EstimateOptions prism;
  prism.sheet_gap = INFINITY;
  prism.diff.sheet_split = 0.0;
  const NoiseEstimate mixed = run(points, {}, prism);
  EXPECT_GT(mean(mixed.sigma), 3.0 * kNoiseHigh);
}

TEST_P(Estimate, ProgressReachesTheEndAndCanCancel) {
  const NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 12);
  double last_fits = 0.0;
  EstimateOptions options;
  options.progress = [&](std::string_view stage, double fraction) {
    if (stage == "fits") last_fits = fraction;
    EXPECT_GE(fraction, 0.0);
    EXPECT_LE(fraction, 1.0);
    return true;
  };
  const NoiseEstimate done = run(sphere.positions, {}, options);
  EXPECT_FALSE(done.cancelled);
  EXPECT_DOUBLE_EQ(last_fits, 1.0);

  options.progress = [](std::string_view, double) { return false; };
  const NoiseEstimate cancelled = run(sphere.positions, {}, options);
  EXPECT_TRUE(cancelled.cancelled);
  EXPECT_TRUE(cancelled.sigma.empty());
}

TEST_P(Estimate, DuplicatedPointsStillGetAnEstimate) {
  NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 13);
  const Points copy = sphere.positions;
  sphere.positions.insert(sphere.positions.end(), copy.begin(), copy.begin() + 1000);
  const NoiseEstimate estimate = run(sphere.positions);
  EXPECT_EQ(estimate.without_estimate, 0u);
  for (double sigma : estimate.sigma) ASSERT_TRUE(std::isfinite(sigma));
}

// r = 0 at the block, so it has no fit of its own. vb's bells of support r reach it from no
// other fit: NaN. diff's of 2.83 r reach it from the surface fits whose squares hold it.
TEST_P(Estimate, ABlockOfMoreThanKCoincidentPointsHasNoFitOfItsOwn) {
  NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 16);
  const std::size_t clean = sphere.positions.size();
  sphere.positions.insert(sphere.positions.end(), 150, sphere.positions[10]);  // r = 0 there
  const NoiseEstimate estimate = run(sphere.positions);
  EXPECT_LT(estimate.without_estimate, 200u);
  std::size_t finite = 0;
  for (std::size_t i = 0; i < clean; ++i) finite += std::isfinite(estimate.sigma[i]);
  EXPECT_GE(finite, clean - 50);
  std::vector<bool> on_surface(sphere.positions.size(), false);
  for (std::size_t i = 0; i < clean; ++i) on_surface[i] = std::isfinite(estimate.sigma[i]);
  const double surface = median_where(estimate.sigma, on_surface);
  for (std::size_t i = clean; i < sphere.positions.size(); ++i) {
    if (GetParam() == NoiseMethod::vb) {
      ASSERT_TRUE(std::isnan(estimate.sigma[i])) << i;
    } else {
      ASSERT_NEAR(estimate.sigma[i] / surface, 1.0, 0.3) << i;  // NaN fails too
    }
  }
  for (double coverage : estimate.coverage) ASSERT_GE(coverage, minimum_coverage(GetParam()));
}

TEST_P(Estimate, NonFiniteOrZeroGivenNormalsFallBackToPca) {
  NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 17);
  Points normals = sphere.normals;
  normals[0] = Eigen::Vector3d(std::nan(""), 0.0, 1.0);
  normals[1] = Eigen::Vector3d(INFINITY, 0.0, 0.0);
  normals[2] = Eigen::Vector3d::Zero();
  normals[3] = Eigen::Vector3d(1e200, 1e200, 0.0);  // overflows a plain squared norm
  const NoiseEstimate estimate = run(sphere.positions, normals);
  EXPECT_EQ(estimate.without_estimate, 0u);
  for (double sigma : estimate.sigma) ASSERT_TRUE(std::isfinite(sigma));
}

INSTANTIATE_TEST_SUITE_P(Scheduled, Estimate, ::testing::Values(NoiseMethod::diff, NoiseMethod::vb),
                         method_name);

TEST(EstimatePeers, ReportProgressAndCanCancel) {
  // 40,000 points: two batches of the peers' reports (32,768 points each at k = 100), so a
  // cancel at the first report stops before the end.
  const NoisySphere sphere = noisy_sphere(40000, 1.0, 1.0, 14);
  for (NoiseMethod method : {NoiseMethod::plane, NoiseMethod::jet2, NoiseMethod::jet4}) {
    SCOPED_TRACE(std::string(to_string(method)));
    EstimateOptions options;
    options.method = method;
    options.k = 100;
    std::vector<double> fractions;
    options.progress = [&](std::string_view stage, double fraction) {
      EXPECT_EQ(stage, "fits");
      fractions.push_back(fraction);
      return true;
    };
    const NoiseEstimate done = estimate_noise(sphere.positions, {}, options);
    EXPECT_FALSE(done.cancelled);
    EXPECT_EQ(fractions, (std::vector<double>{32768.0 / 40000.0, 1.0}));
    options.progress = {};
    EXPECT_EQ(estimate_noise(sphere.positions, {}, options).sigma, done.sigma);  // no change

    int calls = 0;
    options.progress = [&](std::string_view, double) { return ++calls > 1; };
    const NoiseEstimate cancelled = estimate_noise(sphere.positions, {}, options);
    EXPECT_TRUE(cancelled.cancelled);
    EXPECT_TRUE(cancelled.sigma.empty());
    EXPECT_EQ(calls, 1);
  }
  // A batch holds fewer points for a larger k (its work grows with k): 16,384 at k = 201.
  EstimateOptions wide;
  wide.method = NoiseMethod::plane;
  wide.k = 201;
  std::vector<double> fractions;
  wide.progress = [&](std::string_view, double fraction) {
    fractions.push_back(fraction);
    return true;
  };
  const std::span<const Eigen::Vector3d> half(sphere.positions.data(), 20000);
  estimate_noise(half, {}, wide);
  EXPECT_EQ(fractions, (std::vector<double>{16384.0 / 20000.0, 1.0}));
}

TEST(EstimateDiff, WildPointsNearTheSurfaceDoNotSpoilTheirNeighbours) {
  // A noisy unit square, every 10th point with 6 times the noise (mixed pixels): the wild
  // points stay on the surface's sheet, so they are members of the neighbourhoods, and spoil the
  // predictions they take part in unless they leave the candidates (DiffOptions::exclude). The
  // estimate is the Gaussian core's.
  constexpr int kPoints = 20000;
  constexpr double kNoise = 0.001;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, kNoise);
  Points points;
  std::vector<bool> inlier;
  for (int i = 0; i < kPoints; ++i) {
    const double x = uniform(rng), y = uniform(rng);
    const bool wild = i % 10 == 0;
    points.emplace_back(x, y, (wild ? 6.0 : 1.0) * gauss(rng));
    inlier.push_back(!wild && std::min({x, y, 1.0 - x, 1.0 - y}) > 0.1);
  }
  const NoiseEstimate estimate = estimate_with(NoiseMethod::diff, points);
  const double with = median_where(estimate.sigma, inlier) / kNoise;
  EstimateOptions keep;
  keep.diff.exclude = 0.0;
  const double without =
      median_where(estimate_with(NoiseMethod::diff, points, {}, keep).sigma, inlier) / kNoise;
  std::printf("inliers' median sigma / truth: %.3f, without excluding wild points %.3f\n", with,
              without);
  // 1.09 and 1.21 when written: the trimming alone leaves twice the excess.
  EXPECT_NEAR(with, 1.0, 0.15);
  EXPECT_GT(without, with + 0.05);
}

TEST(EstimateDiff, ProfileLinesReadTheNoiseInTheirPlane) {
  // A plane scanned along parallel lines 10 spacings apart (a profile scanner, or a mesh's
  // cross-sections), the noise along the plane's normal, so within each line's own plane. The
  // nearest neighbours all lie on the centre's line: a frame grown from them takes the line's
  // plane for the tangent plane, the other lines for other sheets, and reads nothing.
  constexpr double kSpacing = 0.01, kNoise = 0.5 * kSpacing;
  std::mt19937_64 rng(22);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Points points;
  std::vector<bool> inner;
  for (int line = 0; line < 30; ++line) {
    for (int i = 0; i < 300; ++i) {
      // Lines are not ruled straight: 0.3 spacings of wobble across them.
      const double x = (10.0 * line + 0.3 * gauss(rng)) * kSpacing, y = i * kSpacing;
      points.emplace_back(x, y, kNoise * gauss(rng));
      inner.push_back(line >= 5 && line < 25 && i >= 50 && i < 250);
    }
  }
  const NoiseEstimate estimate = estimate_with(NoiseMethod::diff, points);
  const double read = median_where(estimate.sigma, inner) / kNoise;
  std::printf("inner points' median sigma / truth: %.3f\n", read);
  EXPECT_NEAR(read, 1.0, 0.1);
}

// Two concentric spheres 0.4 r apart, each with its own noise, the outer one's 6.7 times
// smaller than the gap: the noise fills the gap between the walls' heights, so the gap rule
// joins them, and a fit would read the gap as noise. Their heights about the sheet's quadric
// fall in two groups, and the split keeps the centre's.
TEST(EstimateDiff, TheWallsOfANoisyThinShellReadTheirOwnNoise) {
  constexpr double kGap = 0.05, kNoiseOuter = kGap / 6.7, kNoiseInner = 0.005;
  const Points points = test::two_walled_sphere(12000, kGap, kNoiseOuter, kNoiseInner, 31);
  const NoiseEstimate split = estimate_with(NoiseMethod::diff, points);
  std::vector<bool> outer(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) outer[i] = i % 2 == 0;
  std::vector<bool> inner(outer.size());
  for (std::size_t i = 0; i < inner.size(); ++i) inner[i] = !outer[i];
  double mean_radius = 0.0;
  for (const FitRecord& fit : split.fits) mean_radius += fit.radius / split.fits.size();
  ASSERT_NEAR(kGap / mean_radius, 0.4, 0.1) << "the set-up must put the walls 0.4 r apart";
  const double outer_read = median_where(split.sigma, outer) / kNoiseOuter;
  const double inner_read = median_where(split.sigma, inner) / kNoiseInner;
  EstimateOptions joined;
  joined.diff.sheet_split = 0.0;
  const NoiseEstimate mixed = estimate_with(NoiseMethod::diff, points, {}, joined);
  const double outer_mixed = median_where(mixed.sigma, outer) / kNoiseOuter;
  std::printf("median sigma / truth: outer %.3f, inner %.3f; without the split, outer %.3f\n",
              outer_read, inner_read, outer_mixed);
  EXPECT_NEAR(outer_read, 1.0, 0.1);
  EXPECT_NEAR(inner_read, 1.0, 0.1);
  EXPECT_GT(outer_mixed, 1.5);  // the gap rule alone joins the walls: the test is not vacuous
}

// The merge bell of support 2.83 r gives every member of a fit's square a weight (at least a
// quarter at the corners, sqrt(2) r): the estimates average more fits, which follows a smooth ramp
// more closely.
TEST(EstimateDiff, TheWiderMergeBellFollowsTheRampMoreClosely) {
  const NoisySphere sphere = noisy_sphere(20000, 0.25, 2.5, 7);
  EstimateOptions narrow;
  narrow.diff.merge_radius = 1.0;
  const NoiseEstimate paper_bell = estimate_with(NoiseMethod::diff, sphere.positions, {}, narrow);
  const NoiseEstimate wide = estimate_with(NoiseMethod::diff, sphere.positions);
  const double narrow_pearson = pearson(paper_bell.sigma, sphere.true_sigma);
  const double wide_pearson = pearson(wide.sigma, sphere.true_sigma);
  std::printf("ramp Pearson: merge bell of r %.4f, of 2.83 r %.4f\n", narrow_pearson, wide_pearson);
  EXPECT_GT(wide_pearson, narrow_pearson + 0.001);
  EXPECT_NEAR(mean(wide.sigma) / mean(paper_bell.sigma), 1.0, 0.01);
}

TEST(EstimateVb, TheDiffMergeRadiusLeavesVbAlone) {
  const NoisySphere sphere = noisy_sphere(3000, 1.0, 1.0, 21);
  EstimateOptions wide;
  wide.diff.merge_radius = 3.0;
  const NoiseEstimate plain = estimate_with(NoiseMethod::vb, sphere.positions);
  const NoiseEstimate other = estimate_with(NoiseMethod::vb, sphere.positions, {}, wide);
  EXPECT_EQ(plain.sigma, other.sigma);
}

TEST(EstimateInput, TooFewSelectedPointsSayTheyAreASelection) {
  // "0 points: at least k + 1 = 101 are needed" had read as if the file were empty.
  const NoisySphere sphere = noisy_sphere(500, 1.0, 1.0, 16);
  std::vector<bool> keep(sphere.positions.size(), false);
  for (std::size_t i = 0; i < 40; ++i) keep[i] = true;
  try {
    estimate_noise_selected(sphere.positions, {}, keep, {});
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(),
                 "40 of the 500 points are selected (by class): at least k + 1 = 101 are needed");
  }
  // A bad given normal is named as the input counts it, not as the subset does.
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = i >= 200;
  std::vector<Eigen::Vector3d> normals = sphere.positions;
  normals[350] = Eigen::Vector3d(1.5e308, 0.0, 1.5e308);  // its length overflows
  EstimateOptions given;
  given.normals = NormalSource::given;
  try {
    estimate_noise_selected(sphere.positions, normals, keep, given);
    FAIL() << "expected invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("point 350 (counted from 0) has an overflowing"),
              std::string::npos)
        << error.what();
  }
}

TEST(EstimateInput, BadInputThrowsInvalidArgument) {
  const NoisySphere sphere = noisy_sphere(100, 1.0, 1.0, 14);
  EXPECT_THROW(estimate_noise(sphere.positions, {}), std::invalid_argument);  // < k + 1
  const Points same(500, Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_THROW(estimate_noise(same, {}), std::invalid_argument);
  EstimateOptions given;
  given.normals = NormalSource::given;
  const NoisySphere bigger = noisy_sphere(500, 1.0, 1.0, 15);
  EXPECT_THROW(estimate_noise(bigger.positions, {}, given), std::invalid_argument);
  Points bad = bigger.positions;
  bad[3].y() = std::nan("");
  EXPECT_THROW(estimate_noise(bad, {}), std::invalid_argument);
  EstimateOptions plane;
  plane.method = NoiseMethod::plane;
  plane.k = 2;  // three coefficients need at least three neighbours
  EXPECT_THROW(estimate_noise(bigger.positions, {}, plane), std::invalid_argument);
  const auto diff_refused = [&](auto change) {
    EstimateOptions options;
    change(options.diff);
    EXPECT_THROW(estimate_noise(bigger.positions, {}, options), std::invalid_argument);
  };
  diff_refused([](DiffOptions& d) { d.merge_radius = 0.5; });  // a leaf could get no weight
  diff_refused([](DiffOptions& d) { d.merge_radius = std::nan(""); });
  diff_refused([](DiffOptions& d) { d.weight_radius = 0.0; });
  diff_refused([](DiffOptions& d) { d.sheet_split = 1.0; });  // would part any sheet
  diff_refused([](DiffOptions& d) { d.sheet_split = -0.1; });
  diff_refused([](DiffOptions& d) { d.trim = -1.0; });
  diff_refused([](DiffOptions& d) { d.exclude = std::nan(""); });
  diff_refused([](DiffOptions& d) { d.degree = 3; });
  diff_refused([](DiffOptions& d) { d.neighbours = 2; });  // a plane has three terms
  diff_refused([](DiffOptions& d) {
    d.degree = 2;
    d.neighbours = 5;  // a quadric has six
  });
  // Every method's options are checked whichever runs, as the CLI checks every flag.
  for (const NoiseMethod method : {NoiseMethod::vb, NoiseMethod::plane, NoiseMethod::jet4}) {
    EstimateOptions options;
    options.method = method;
    options.diff.degree = 3;
    EXPECT_THROW(estimate_noise(bigger.positions, {}, options), std::invalid_argument);
  }
}

TEST(EstimateInput, FitOptionsAndTheSheetGapOutOfRangeThrowInsteadOfFailingEveryPoint) {
  // A min_lattice below 4 wrote past the normal equations (a segfault); the others gave NaN at
  // every point, silently.
  const NoisySphere sphere = noisy_sphere(500, 1.0, 1.0, 15);
  const auto refused = [&](auto change) {
    for (const NoiseMethod method : {NoiseMethod::vb, NoiseMethod::diff}) {
      EstimateOptions options;
      options.method = method;
      change(options);
      EXPECT_THROW(estimate_noise(sphere.positions, {}, options), std::invalid_argument);
    }
  };
  refused([](EstimateOptions& o) { o.fit.min_lattice = 0; });
  refused([](EstimateOptions& o) { o.fit.min_lattice = 3; });
  refused([](EstimateOptions& o) { o.fit.max_lattice = 3; });  // below min_lattice
  refused([](EstimateOptions& o) { o.fit.max_lattice = kMaxLattice + 1; });
  refused([](EstimateOptions& o) { o.fit.max_coefficient_fraction = 0.0; });
  refused([](EstimateOptions& o) { o.fit.vb.max_iterations = 0; });
  refused([](EstimateOptions& o) { o.fit.vb.a0 = -1.0; });
  refused([](EstimateOptions& o) { o.fit.vb.b0_factor = std::nan(""); });
  refused([](EstimateOptions& o) { o.fit.vb.alpha_w_factor = 0.0; });
  refused([](EstimateOptions& o) { o.fit.vb.tolerance = -1e-10; });
  refused([](EstimateOptions& o) { o.sheet_gap = 0.0; });
  refused([](EstimateOptions& o) { o.sheet_gap = -1.0; });
  refused([](EstimateOptions& o) { o.sheet_gap = std::nan(""); });
  // The paper's prism, no sheet rule, is sheet_gap = infinity: accepted.
  EstimateOptions prism;
  prism.method = NoiseMethod::vb;
  prism.sheet_gap = std::numeric_limits<double>::infinity();
  EXPECT_EQ(estimate_noise(sphere.positions, {}, prism).sigma.size(), sphere.positions.size());
  // A single fit refuses them too, rather than reading memory it never wrote.
  Points flat;
  for (int i = 0; i < 200; ++i) flat.emplace_back(std::cos(i) * 0.9, std::sin(2.0 * i) * 0.9, 0.0);
  FitOptions small;
  small.min_lattice = 1;
  EXPECT_THROW(fit_height_field(flat, 1.0, small), std::invalid_argument);
}

}  // namespace
}  // namespace vbnoise
