#include "vbnoise/merge.hpp"

#include <limits>

namespace vbnoise {

MergedEstimates merge_fits(std::span<const Eigen::Vector3d> points,
                           std::span<const FitInput> inputs, std::span<const FitRecord> records) {
  const std::size_t count = points.size();
  MergedEstimates merged;
  merged.sigma.assign(count, 0.0);
  merged.lattice.assign(count, 0.0);
  std::vector<double> weight(count, 0.0);
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    const FitRecord& record = records[j];
    if (record.status != FitStatus::ok) continue;
    const Eigen::Vector3d& centre = points[record.centre];
    for (std::uint32_t i : inputs[j].members) {
      const double phi = bell_weight((points[i] - centre).norm(), record.radius);  // Eq. 27
      merged.sigma[i] += phi * record.sigma;
      merged.lattice[i] += phi * record.m;
      weight[i] += phi;  // Eq. 28, over the fits that gave an estimate
    }
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (weight[i] > 0.0) {
      merged.sigma[i] /= weight[i];  // Eq. 29
      merged.lattice[i] /= weight[i];
    } else {
      merged.sigma[i] = std::numeric_limits<double>::quiet_NaN();
      merged.lattice[i] = std::numeric_limits<double>::quiet_NaN();
      ++merged.without_estimate;
    }
  }
  return merged;
}

}  // namespace vbnoise
