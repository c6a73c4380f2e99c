#include "input_checks.hpp"

#include <stdexcept>

#include "vbnoise/box.hpp"
#include "vbnoise/estimate.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::cli {

void check_coordinates(const std::string& path, std::span<const Eigen::Vector3d> positions) {
  if (positions.empty()) return;
  const Box box = bounding_box(positions);
  try {
    check_extent(box.lo, box.hi);
  } catch (const std::invalid_argument& error) {
    throw io::IoError(path + ": " + error.what());
  }
}

}  // namespace vbnoise::cli
