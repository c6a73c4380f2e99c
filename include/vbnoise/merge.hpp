// Merging the local estimates into per-point values (Eq. 27-29, method.md §4).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "vbnoise/fit_input.hpp"
#include "vbnoise/model_selection.hpp"

namespace vbnoise {

/// The outcome of one scheduled fit.
struct FitRecord {
  std::uint32_t centre = 0;  // index of the centre point
  double radius = 0.0;       // r, input units
  int point_count = 0;       // points in the fit
  double sigma = 0.0;        // sigma_surf, input units (NaN unless status is ok)
  int m = 0;                 // selected lattice side (vb; 0 unless status is ok, 0 for diff)
  double c_kl = 0.0;         // C_KL of the selected lattice (vb; 0 for diff)
  FitStatus status = FitStatus::ok;
};

/// Per-point merged estimates.
struct MergedEstimates {
  std::vector<double> sigma;         // Eq. 29: sum phi sigma_surf / sum phi, input units; NaN if no
                                     // successful fit covers the point
  std::vector<double> lattice;       // the same bell-weighted mean of the lattice side m (Fig. 2d)
  std::size_t without_estimate = 0;  // points whose sigma is NaN
};

/// Accumulates every successful fit into its members in schedule order (`inputs[j]` produced
/// `records[j]`): sigma_acc += phi sigma_surf, lattice_acc += phi m, weight += phi, then
/// divides. The fixed order makes the sums, and so the output bits, independent of threads.
MergedEstimates merge_fits(std::span<const Eigen::Vector3d> points,
                           std::span<const FitInput> inputs, std::span<const FitRecord> records);

}  // namespace vbnoise
