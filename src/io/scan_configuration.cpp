// Stanford scan configuration files (.conf), as shipped with the Stanford 3D Scanning
// Repository's range scans: "camera ..." lines (ignored) and one "bmesh FILE tx ty tz qx qy qz
// qw" line per scan. The scans are read with read_point_cloud and merged.
#include "vbnoise/io/scan_configuration.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <exception>

#include <sstream>

#include "formats.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::io {

namespace {

ScanPlacement parse_bmesh_line(const std::filesystem::path& conf, std::string_view line,
                               std::size_t line_number) {
  std::istringstream fields{std::string(line)};
  std::string keyword, file;
  double values[7];
  fields >> keyword >> file;
  for (double& value : values) fields >> value;
  std::string extra;
  if (!fields || (fields >> extra)) {
    detail::fail(conf,
                 fmt::format("line {}: expected 'bmesh FILE tx ty tz qx qy qz qw'", line_number));
  }
  const Eigen::Quaterniond q(values[6], values[3], values[4], values[5]);  // (w, x, y, z)
  if (!(q.norm() > 0.0)) detail::fail(conf, fmt::format("line {}: zero quaternion", line_number));
  return {conf.parent_path() / file, Eigen::Vector3d(values[0], values[1], values[2]),
          q.normalized()};
}

/// One listed scan; its errors name the scan set first, since that is the file the user gave.
PointCloud read_scan(const std::filesystem::path& conf, const std::filesystem::path& scan) {
  try {
    return read_point_cloud(scan);
  } catch (const IoError& error) {
    detail::fail(conf, fmt::format("scan {}", error.what()));
  }
}

}  // namespace

std::vector<ScanPlacement> read_scan_placements(const std::filesystem::path& conf) {
  const std::string bytes = detail::read_file_bytes(conf);
  std::vector<ScanPlacement> placements;
  detail::LineCursor cursor(bytes);
  std::string_view line;
  while (cursor.next(line)) {
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string_view::npos || line[start] == '#') continue;
    if (line.substr(start).starts_with("camera")) continue;
    if (!line.substr(start).starts_with("bmesh")) {
      detail::fail(conf, fmt::format("line {}: unknown keyword (expected camera or bmesh)",
                                     cursor.line_number()));
    }
    placements.push_back(parse_bmesh_line(conf, line.substr(start), cursor.line_number()));
  }
  if (placements.empty()) detail::fail(conf, "no bmesh line: the configuration lists no scan");
  return placements;
}

Eigen::Matrix3d scan_rotation(const ScanPlacement& placement) {
  return placement.rotation.toRotationMatrix().transpose();
}

Eigen::Vector3d place_point(const ScanPlacement& placement, const Eigen::Vector3d& p) {
  return scan_rotation(placement) * p + placement.translation;
}

PointCloud read_scan_configuration(const std::filesystem::path& conf) {
  PointCloud merged;
  std::vector<double> scan_index;
  bool all_have_normals = true;
  const std::vector<ScanPlacement> placements = read_scan_placements(conf);
  // All scans first, so that the merged arrays are allocated once: growing them scan by scan
  // took about a tenth of reading the bunny, in copies and page faults. The scans are read in
  // parallel, in the caller's task arena (the CLI's --threads); each scan's error is kept, and
  // the first in the list is thrown, as a serial read would.
  std::vector<PointCloud> scans(placements.size());
  std::vector<std::exception_ptr> errors(placements.size());
  tbb::parallel_for(std::size_t{0}, placements.size(), [&](std::size_t s) {
    try {
      // Case-insensitive, as the reader picks the format: a self.CONF listing itself recursed
      // until the stack overflowed.
      if (detail::to_lower(placements[s].file.extension().string()) == ".conf") {
        detail::fail(conf, "a scan set cannot list another scan set (" +
                               placements[s].file.filename().string() + ")");
      }
      scans[s] = read_scan(conf, placements[s].file);
      scans[s].scalars = {};  // not merged: only the positions, normals and scan index are
    } catch (...) {
      errors[s] = std::current_exception();
      scans[s] = {};
    }
  });
  std::size_t total = 0;
  for (std::size_t s = 0; s < scans.size(); ++s) {
    if (errors[s]) std::rethrow_exception(errors[s]);
    total += scans[s].size();
    all_have_normals = all_have_normals && scans[s].has_normals();
  }
  std::vector<std::size_t> first(scans.size() + 1, 0);  // each scan's first merged index
  for (std::size_t s = 0; s < scans.size(); ++s) first[s + 1] = first[s] + scans[s].size();
  merged.positions.resize(total);
  if (all_have_normals) merged.normals.resize(total);
  scan_index.resize(total);
  tbb::parallel_for(std::size_t{0}, scans.size(), [&](std::size_t s) {
    const PointCloud& scan = scans[s];
    const Eigen::Matrix3d rotation = scan_rotation(placements[s]);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      merged.positions[first[s] + i] = rotation * scan.positions[i] + placements[s].translation;
      if (all_have_normals) merged.normals[first[s] + i] = rotation * scan.normals[i];
      scan_index[first[s] + i] = static_cast<double>(s);
    }
  });
  if (!all_have_normals) merged.normals.clear();
  merged.scalars.push_back({"scalar_scan", std::move(scan_index)});
  return merged;
}

}  // namespace vbnoise::io
