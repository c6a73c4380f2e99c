// The mechanism the diff method exists for: shape at a scale between the point spacing d and
// the fit radius r, which a polynomial or a B-spline lattice over r reads as noise.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "vbnoise/estimate.hpp"
#include "vbnoise/peers.hpp"
#include "vbnoise/point_index.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise {
namespace {

using Points = std::vector<Eigen::Vector3d>;

/// Noisy samples of z = A sin(2 pi x / L) sin(2 pi y / L) over the unit square, L = 4 r and
/// A = 1 d, r and d those of the clean points, noise of 0.5 d along the surface normal.
struct Relief {
  Points noisy;
  std::vector<bool> interior;  // at least 2 r from the square's border
  double realised_rms = 0.0;   // RMS of the applied displacements of the interior points
};

Relief make_relief(int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Points flat;
  for (int i = 0; i < count; ++i) flat.emplace_back(uniform(rng), uniform(rng), 0.0);
  const PointIndex flat_index(flat);
  const double d = mean_nearest_neighbour_distance(flat_index);
  double r = 0.0;  // mean distance to the k = 100th neighbour, the fits' radius
  std::vector<std::uint32_t> indices;
  std::vector<double> squared;
  for (const Eigen::Vector3d& p : flat) {
    flat_index.k_nearest(p, 101, indices, squared);
    r += std::sqrt(squared.back()) / count;
  }
  const double wavelength = 4.0 * r, amplitude = d, k = 2.0 * std::numbers::pi / wavelength;
  Points clean, normals;
  for (const Eigen::Vector3d& p : flat) {
    const double sx = std::sin(k * p.x()), sy = std::sin(k * p.y());
    clean.emplace_back(p.x(), p.y(), amplitude * sx * sy);
    const double fx = amplitude * k * std::cos(k * p.x()) * sy;
    const double fy = amplitude * k * sx * std::cos(k * p.y());
    normals.push_back(Eigen::Vector3d(-fx, -fy, 1.0).normalized());
  }
  Relief relief;
  relief.noisy = clean;
  const std::vector<double> sigma(clean.size(), 0.5 * d);
  const NormalNoise noise = displace_along_normals(relief.noisy, normals, sigma, 0.0, seed + 1);
  double squares = 0.0;
  int inside = 0;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    const Eigen::Vector3d& p = clean[i];
    relief.interior.push_back(std::min({p.x(), p.y(), 1.0 - p.x(), 1.0 - p.y()}) > 2.0 * r);
    if (!relief.interior.back()) continue;
    squares += noise.displacement[i] * noise.displacement[i];
    ++inside;
  }
  relief.realised_rms = std::sqrt(squares / inside);
  return relief;
}

double interior_mean(const std::vector<double>& sigma, const std::vector<bool>& interior) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    if (!interior[i]) continue;
    sum += sigma[i];
    ++count;
  }
  return sum / count;
}

TEST(Relief, DiffReadsTheNoiseWhereFitsOverTheRadiusReadTheShape) {
  const Relief relief = make_relief(30000, 21);
  const auto reading = [&](NoiseMethod method) {
    EstimateOptions options;
    options.method = method;
    const NoiseEstimate e = estimate_noise(relief.noisy, {}, options);
    return interior_mean(e.sigma, relief.interior) / relief.realised_rms;
  };
  const double diff = reading(NoiseMethod::diff);
  const double vb = reading(NoiseMethod::vb);
  const double jet2 = reading(NoiseMethod::jet2);
  const double jet4 = reading(NoiseMethod::jet4);
  std::printf(
      "relief L = 4 r, A = 1 d, noise 0.5 d: estimate / realised RMS: diff %.3f, vb %.3f, "
      "jet2 %.3f, jet4 %.3f\n",
      diff, vb, jet2, jet4);
  EXPECT_NEAR(diff, 1.0, 0.05);
}

}  // namespace
}  // namespace vbnoise
