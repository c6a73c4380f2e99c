// libFuzzer harness: the whole estimate pipeline (k-d tree, spacing, schedule, VB fits or a
// peer, merge) on at most 2,000 points with k = 8. The first two bytes pick the coordinate
// encoding and the options; the rest are the points. int8 coordinates make the degenerate
// geometry a fuzzer rarely finds with floats: duplicates, lines, planes, grids; float64 ones
// reach 1e300 and denormals. Non-finite coordinates must be refused with invalid_argument.
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fuzz_checks.hpp"
#include "vbnoise/estimate.hpp"

namespace {

constexpr std::size_t kMaxPoints = 2000;

/// Reads coordinates of `width` bytes (1: int8, 4: float32, 8: float64) from `data`.
std::vector<Eigen::Vector3d> decode_points(const std::uint8_t* data, std::size_t size,
                                           std::size_t width) {
  std::vector<Eigen::Vector3d> points;
  for (std::size_t at = 0; at + 3 * width <= size && points.size() < kMaxPoints; at += 3 * width) {
    Eigen::Vector3d p;
    for (int axis = 0; axis < 3; ++axis) {
      const std::uint8_t* value = data + at + axis * width;
      if (width == 1) {
        p[axis] = static_cast<std::int8_t>(*value);
      } else if (width == 4) {
        float f;
        std::memcpy(&f, value, 4);
        p[axis] = f;
      } else {
        std::memcpy(&p[axis], value, 8);
      }
    }
    points.push_back(p);
  }
  return points;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  if (size < 2) return 0;
  constexpr std::size_t kWidths[3] = {1, 4, 8};
  const std::uint8_t flags = data[1];
  const std::vector<Eigen::Vector3d> points =
      decode_points(data + 2, size - 2, kWidths[data[0] % 3]);
  std::vector<Eigen::Vector3d> normals;
  if (flags & 1) {  // arbitrary normals, zero and non-finite ones included
    for (std::size_t i = 0; i < points.size(); ++i) {
      normals.push_back(points[(7 * i + 3) % points.size()] - points[i]);
    }
  }
  EstimateOptions options;
  options.threads = 1;
  constexpr NoiseMethod kMethods[5] = {NoiseMethod::diff, NoiseMethod::vb, NoiseMethod::plane,
                                       NoiseMethod::jet2, NoiseMethod::jet4};
  options.method = kMethods[(flags >> 1) % 5];
  options.k = options.method == NoiseMethod::jet4 ? 16 : 8;  // jet4 needs 15 coefficients
  constexpr NormalSource kSources[3] = {NormalSource::automatic, NormalSource::given,
                                        NormalSource::pca};
  options.normals = kSources[(flags >> 3) % 3];
  if (flags & 0x40) options.fit.selection = SelectionRule::exhaustive;
  NoiseEstimate estimate;
  try {
    estimate = estimate_noise(points, normals, options);
  } catch (const std::invalid_argument&) {
    return 0;  // the documented refusals: too few points, non-finite, coincident, ...
  }
  if (estimate.sigma.size() != points.size()) fuzz::finding("sigma is not one per point");
  for (double sigma : estimate.sigma) {
    if (sigma < 0.0) fuzz::finding("a negative sigma");
  }
  if (!estimate.lattice.empty() && estimate.lattice.size() != points.size()) {
    fuzz::finding("lattice is not one per point");
  }
  return 0;
}
