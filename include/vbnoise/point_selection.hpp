// Estimating on part of a cloud (LiDAR classes such as ground and building) while keeping the
// indices of the whole: the rest get NaN.
#pragma once

#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "vbnoise/estimate.hpp"

namespace vbnoise {

/// Parses "2,6" into {2, 6}: comma-separated integers 0-255; false on anything else.
bool parse_class_list(std::string_view text, std::vector<int>& classes);

/// keep[i] is true when classification[i] is one of `classes`.
std::vector<bool> select_classes(std::span<const double> classification,
                                 const std::vector<int>& classes);

/// An estimate of (positions, normals): estimate_noise, or estimate_noise_tiled with its tiles.
using SubsetEstimate = std::function<NoiseEstimate(std::span<const Eigen::Vector3d> positions,
                                                   std::span<const Eigen::Vector3d> normals)>;

/// `estimate` (default: estimate_noise with `options`) on the points with keep[i] only,
/// scattered back to the whole set: the other points get NaN sigma, lattice and coverage, and
/// fit centres index the whole set. without_estimate counts the selected points without an
/// estimate only. `options` are those `estimate` runs with (its k and normal source are checked
/// here, so that messages count points as the whole set does). Throws std::invalid_argument as
/// estimate_noise does, and when `keep` has the wrong size.
NoiseEstimate estimate_noise_selected(std::span<const Eigen::Vector3d> positions,
                                      std::span<const Eigen::Vector3d> normals,
                                      const std::vector<bool>& keep,
                                      const EstimateOptions& options = {},
                                      const SubsetEstimate& estimate = {});

}  // namespace vbnoise
