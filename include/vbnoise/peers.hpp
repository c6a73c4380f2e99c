// The simple peers users have today, over the same k-nearest neighbourhoods as vbnoise:
// the residual standard deviation to a least-squares plane (what CloudCompare's Roughness
// measures) and to a degree-2 polynomial height field (what CGAL's jet fitting fits).
#pragma once

#include <string_view>
#include <vector>

#include "vbnoise/point_index.hpp"

namespace vbnoise {

/// Which local model a per-point noise estimate comes from.
enum class NoiseMethod {
  vb,     // the paper's VB B-spline fits, scheduled and merged (the default)
  plane,  // least-squares plane through the k + 1 nearest points (the point and k neighbours)
  jet2,   // least-squares quadric height field z = f(x, y) in their PCA frame
};
bool parse_noise_method(std::string_view text, NoiseMethod& method);
std::string_view to_string(NoiseMethod method);

/// Per point: sqrt(RSS / (n - p)) of the residuals of the k + 1 nearest points (itself
/// included) to the least-squares model with p parameters (3 for the plane, 6 for jet2),
/// measured along the model's normal (the plane's) in input units. Requires more than k
/// points and k + 1 > p. Runs on `threads` threads (0 = all); the result does not depend on it.
std::vector<double> peer_noise_sigma(const PointIndex& index, int k, NoiseMethod method,
                                     int threads = 0);

}  // namespace vbnoise
