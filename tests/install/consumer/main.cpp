// Estimates the noise of a generated noisy sphere through the installed library.
#include <cmath>
#include <cstdio>
#include <vbnoise/estimate.hpp>
#include <vbnoise/synthetic.hpp>

int main() {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 3000; ++i) {  // a Fibonacci sphere with a ripple as the "noise"
    const double z = 1.0 - 2.0 * (i + 0.5) / 3000, r = std::sqrt(1 - z * z), a = 2.39996 * i;
    const double bump = 1.0 + 0.002 * std::sin(37.0 * i);
    points.emplace_back(bump * r * std::cos(a), bump * r * std::sin(a), bump * z);
  }
  const vbnoise::NoiseEstimate e = vbnoise::estimate_noise(points, {});
  std::printf("points %zu mean_spacing %.6g sigma[0] %.6g\n", e.sigma.size(), e.mean_spacing,
              e.sigma[0]);
  return e.sigma.size() == points.size() && std::isfinite(e.sigma[0]) ? 0 : 1;
}
