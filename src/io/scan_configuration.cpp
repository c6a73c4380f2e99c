// Stanford scan configuration files (.conf), as shipped with the Stanford 3D Scanning
// Repository's range scans: "camera ..." lines (ignored) and one "bmesh FILE tx ty tz qx qy qz
// qw" line per scan. The scans are read with read_point_cloud and merged. '#' starts a comment,
// anywhere on a line; a UTF-8 byte order mark first is skipped. The keywords are whole words
// ("bmeshX" is unknown). The format has no quoting: a file name cannot hold a blank.
#include "vbnoise/io/scan_configuration.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <vector>

#include "formats.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::io {

namespace {

/// `tokens`: "bmesh", the file, then 7 numbers.
ScanPlacement parse_bmesh_line(const std::filesystem::path& conf,
                               const std::vector<std::string_view>& tokens,
                               std::size_t line_number) {
  const auto fail_line = [&](const std::string& message) {
    detail::fail(conf, fmt::format("line {}: {}", line_number, message));
  };
  if (tokens.size() != 9) {
    fail_line(fmt::format(
        "expected 'bmesh FILE tx ty tz qx qy qz qw', found {} values after "
        "bmesh{}",
        tokens.size() - 1, tokens.size() > 9 ? " (a file name cannot hold a blank here)" : ""));
  }
  double values[7];
  for (std::size_t i = 0; i < 7; ++i) {
    if (!detail::parse_double(tokens[i + 2], values[i]) || !std::isfinite(values[i])) {
      fail_line(fmt::format("bad number {}", detail::quote_token(tokens[i + 2])));
    }
  }
  Eigen::Quaterniond q(values[6], values[3], values[4], values[5]);  // (w, x, y, z)
  // Scaled by its largest part first: the norm of (0, 0, 1e200, 1e200) overflowed and that of
  // (0, 0, 3e-170, 3e-170) underflowed to a "zero quaternion".
  const double largest = q.coeffs().cwiseAbs().maxCoeff();
  if (!(largest > 0.0)) fail_line("zero quaternion");
  q.coeffs() /= largest;
  return {conf.parent_path() / std::string(tokens[1]),
          Eigen::Vector3d(values[0], values[1], values[2]), q.normalized()};
}

/// One listed scan; its errors name the scan set first, since that is the file the user gave.
PointCloud read_scan(const std::filesystem::path& conf, const std::filesystem::path& scan,
                     const ReadOptions& options) {
  try {
    return read_point_cloud(scan, options);
  } catch (const IoError& error) {
    detail::fail(conf, fmt::format("scan {}", error.what()));
  }
}

}  // namespace

std::vector<ScanPlacement> read_scan_placements(const std::filesystem::path& conf) {
  const std::string bytes = detail::read_file_bytes(conf);
  std::vector<ScanPlacement> placements;
  detail::LineCursor cursor(bytes, std::string_view(bytes).starts_with("\xEF\xBB\xBF") ? 3 : 0);
  std::string_view line;
  std::vector<std::string_view> tokens;
  while (cursor.next(line)) {
    // A comment starts at a '#' that starts a word: a scan may be named a#1.ply.
    std::size_t hash = line.find('#');
    while (hash != std::string_view::npos && hash > 0 && !detail::is_blank(line[hash - 1])) {
      hash = line.find('#', hash + 1);
    }
    detail::split_blanks(line.substr(0, hash), tokens);
    if (tokens.empty() || tokens[0] == "camera") continue;
    if (tokens[0] != "bmesh") {
      detail::fail(conf, fmt::format("line {}: unknown keyword {} (expected camera or bmesh)",
                                     cursor.line_number(), detail::quote_token(tokens[0])));
    }
    placements.push_back(parse_bmesh_line(conf, tokens, cursor.line_number()));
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

PointCloud read_scan_configuration(const std::filesystem::path& conf, const ReadOptions& options) {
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
      scans[s] = read_scan(conf, placements[s].file, options);
      // Not merged: only the positions, normals and scan index are (comments neither: 20 scans
      // of a million comment lines each had been held to the end of the merge).
      scans[s].scalars = {};
      scans[s].comments = {};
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
  for (const PointCloud& scan : scans) {
    merged.double_normals |= all_have_normals && scan.double_normals;
  }
  merged.scalars.push_back({"scalar_scan", std::move(scan_index)});
  return merged;
}

}  // namespace vbnoise::io
