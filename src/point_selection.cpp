// Estimating on a subset of the points (--classes) and scattering the results back.
#include "vbnoise/point_selection.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <limits>
#include <stdexcept>

#include "vbnoise/estimate.hpp"

namespace vbnoise {

bool parse_class_list(std::string_view text, std::vector<int>& classes) {
  classes.clear();
  while (!text.empty()) {
    const std::size_t comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    int value = -1;
    const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (error != std::errc() || end != item.data() + item.size() || value < 0 || value > 255) {
      return false;
    }
    classes.push_back(value);
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
    if (text.empty()) return false;  // a trailing comma
  }
  return !classes.empty();
}

std::vector<bool> select_classes(std::span<const double> classification,
                                 const std::vector<int>& classes) {
  std::vector<bool> keep(classification.size(), false);
  for (std::size_t i = 0; i < classification.size(); ++i) {
    for (int c : classes) keep[i] = keep[i] || classification[i] == c;
  }
  return keep;
}

namespace {

/// values (one per selected point) spread over the whole set, NaN elsewhere.
std::vector<double> scatter(const std::vector<double>& values, const std::vector<bool>& keep) {
  if (values.empty()) return {};
  std::vector<double> whole(keep.size(), std::numeric_limits<double>::quiet_NaN());
  std::size_t next = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) whole[i] = values[next++];
  }
  return whole;
}

}  // namespace

NoiseEstimate estimate_noise_selected(std::span<const Eigen::Vector3d> positions,
                                      std::span<const Eigen::Vector3d> normals,
                                      const std::vector<bool>& keep, const EstimateOptions& options,
                                      const SubsetEstimate& estimate) {
  if (keep.size() != positions.size()) {
    throw std::invalid_argument("selection size differs from the point count");
  }
  if (!normals.empty() && normals.size() != positions.size()) {
    throw std::invalid_argument("normals count differs from the point count");
  }
  // Checked here, so that a message names the point as the input counts it, not the subset.
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (keep[i] && !normals.empty()) check_given_normals(normals.subspan(i, 1), options, i);
  }
  std::vector<Eigen::Vector3d> sub_positions, sub_normals;
  std::vector<std::uint32_t> original;  // sub index -> whole index
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (!keep[i]) continue;
    sub_positions.push_back(positions[i]);
    if (!normals.empty()) sub_normals.push_back(normals[i]);
    original.push_back(static_cast<std::uint32_t>(i));
  }
  // Said here, or the message counts the selected points only ("0 points: ...") and reads as
  // if the file were empty.
  if (sub_positions.size() < static_cast<std::size_t>(std::max(options.k, 0)) + 1) {
    throw std::invalid_argument(
        fmt::format("{} of the {} points are selected (by class): at "
                    "least k + 1 = {} are needed",
                    sub_positions.size(), positions.size(), std::int64_t{options.k} + 1));
  }
  NoiseEstimate e = estimate ? estimate(sub_positions, sub_normals)
                             : estimate_noise(sub_positions, sub_normals, options);
  if (e.cancelled) return e;
  e.sigma = scatter(e.sigma, keep);
  e.lattice = scatter(e.lattice, keep);
  e.coverage = scatter(e.coverage, keep);
  for (FitRecord& fit : e.fits) fit.centre = original[fit.centre];
  return e;
}

}  // namespace vbnoise
