// Checks of an input that every command makes before it measures anything, so that each fails
// with the same clear error as `estimate` (not "the points coincide" for 1e200 coordinates).
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>

namespace vbnoise::cli {

/// Throws io::IoError naming `path` when `positions` (input units) span more or less than
/// estimate's limits (check_extent: squared distances must stay finite and nonzero).
void check_coordinates(const std::string& path, std::span<const Eigen::Vector3d> positions);

}  // namespace vbnoise::cli
