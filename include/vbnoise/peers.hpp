// The simple peers users have today, over the same k-nearest neighbourhoods as vbnoise:
// the residual standard deviation to a least-squares plane (what CloudCompare's Roughness
// measures) and to a degree-2 or degree-4 polynomial height field (what CGAL's jet fitting
// fits; degree 4 is the strongest simple peer on curved shapes).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "vbnoise/box.hpp"
#include "vbnoise/point_index.hpp"

namespace vbnoise {

/// Which local model a per-point noise estimate comes from.
enum class NoiseMethod {
  diff,   // leave-one-out local plane differences, scheduled and merged (the default)
  vb,     // the paper's VB B-spline fits, scheduled and merged
  plane,  // least-squares plane through the k + 1 nearest points (the point and k neighbours)
  jet2,   // least-squares quadric height field z = f(x, y) in their PCA frame
  jet4,   // least-squares degree-4 height field (15 coefficients) in their PCA frame
};
/// True for the methods that run the schedule of local fits and merge them (diff, vb).
bool is_scheduled(NoiseMethod method);
bool parse_noise_method(std::string_view text, NoiseMethod& method);
std::string_view to_string(NoiseMethod method);

/// Per point: sqrt(RSS / (n - p)) of the residuals of the k + 1 nearest points (itself
/// included) to the least-squares model with p parameters (3 plane, 6 jet2, 15 jet4),
/// measured along the model's normal (the plane's) in input units. Requires more than k
/// points and k + 1 > p. Runs on `threads` threads (0 = all); the result does not depend on it.
std::vector<double> peer_noise_sigma(const PointIndex& index, int k, NoiseMethod method,
                                     int threads = 0);

/// Called from the calling thread with the fraction of the points done; false cancels.
using PeerProgress = std::function<bool(double fraction)>;

/// The same for the points flagged in `owned` only (NaN elsewhere), as a tile computes its
/// core: `escaped` counts the owned points whose k + 1 nearest reach past `loaded`. `progress`
/// (optional) is called after each batch of points; when it returns false the run stops there,
/// `cancelled` is set, and the sigma returned is incomplete.
std::vector<double> peer_noise_sigma(const PointIndex& index, int k, NoiseMethod method,
                                     int threads, std::span<const std::uint8_t> owned,
                                     const Box& loaded, std::size_t& escaped,
                                     const PeerProgress& progress, bool& cancelled);

}  // namespace vbnoise
