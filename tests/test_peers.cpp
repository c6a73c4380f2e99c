#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "vbnoise/estimate.hpp"
#include "vbnoise/peers.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise {
namespace {

double mean(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

TEST(Peers, NoisyPlaneGivesTheNoiseToEveryMethod) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 0.002);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5000; ++i) points.emplace_back(uniform(rng), uniform(rng), gauss(rng));
  const PointIndex index(points);
  for (NoiseMethod method : {NoiseMethod::plane, NoiseMethod::jet2, NoiseMethod::jet4}) {
    EXPECT_NEAR(mean(peer_noise_sigma(index, 100, method)) / 0.002, 1.0, 0.05) << to_string(method);
  }
}

TEST(Peers, PlaneOverestimatesOnACurvedSurfaceWhereJetDoesNot) {
  SurfaceSamples sphere = sphere_samples(20000, 1.0, 4);
  const std::vector<double> sigma(sphere.positions.size(), 0.002);
  const NormalNoise noise = displace_along_normals(sphere.positions, sphere.normals, sigma, 0.0, 5);
  double truth = 0.0;
  for (double offset : noise.displacement) truth += offset * offset / noise.displacement.size();
  truth = std::sqrt(truth);
  const PointIndex index(sphere.positions);
  const double plane = mean(peer_noise_sigma(index, 100, NoiseMethod::plane));
  const double jet2 = mean(peer_noise_sigma(index, 100, NoiseMethod::jet2));
  EXPECT_GT(plane / truth, 1.2) << "the plane's residual includes the curvature";
  EXPECT_NEAR(jet2 / truth, 1.0, 0.05);
}

TEST(Peers, Jet4FollowsAQuarticWhereJet2ReadsItAsNoise) {
  // z = 0.5 (x^4 + y^4) + 0.3 x^3 y on [-1, 1]^2: a quartic, which jet2 cannot follow.
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 4000; ++i) {
    const double x = uniform(rng), y = uniform(rng);
    points.emplace_back(x, y, 0.5 * (x * x * x * x + y * y * y * y) + 0.3 * x * x * x * y);
  }
  const PointIndex index(points);
  const double jet2 = mean(peer_noise_sigma(index, 100, NoiseMethod::jet2));
  const double jet4 = mean(peer_noise_sigma(index, 100, NoiseMethod::jet4));
  // Not exactly zero: the PCA frame is tilted against z, where the quartic is not one.
  EXPECT_GT(jet2, 1e-4);
  EXPECT_LT(jet4, 0.05 * jet2);
}

TEST(Peers, EstimateOffersThemAndThreadsChangeNothing) {
  SurfaceSamples sphere = sphere_samples(3000, 1.0, 6);
  EstimateOptions options;
  options.method = NoiseMethod::jet2;
  options.threads = 1;
  const NoiseEstimate one = estimate_noise(sphere.positions, {}, options);
  options.threads = 2;
  const NoiseEstimate two = estimate_noise(sphere.positions, {}, options);
  EXPECT_EQ(one.sigma, two.sigma);
  EXPECT_TRUE(one.fits.empty());
  EXPECT_TRUE(one.lattice.empty());
  EXPECT_GT(one.mean_spacing, 0.0);
}

TEST(Peers, MethodNames) {
  NoiseMethod method{};
  EXPECT_TRUE(parse_noise_method("jet2", method));
  EXPECT_EQ(method, NoiseMethod::jet2);
  EXPECT_TRUE(parse_noise_method("plane", method));
  EXPECT_TRUE(parse_noise_method("vb", method));
  EXPECT_TRUE(parse_noise_method("jet4", method));
  EXPECT_EQ(method, NoiseMethod::jet4);
  EXPECT_TRUE(parse_noise_method("diff", method));
  EXPECT_EQ(method, NoiseMethod::diff);
  EXPECT_EQ(to_string(NoiseMethod::diff), "diff");
  EXPECT_FALSE(parse_noise_method("jet3", method));
}

}  // namespace
}  // namespace vbnoise
