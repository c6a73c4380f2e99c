// Stanford scan configurations (.conf): range scans and the rigid motions that align them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_cloud.hpp"

namespace vbnoise::io {

/// One `bmesh FILE tx ty tz qx qy qz qw` line.
struct ScanPlacement {
  std::filesystem::path file;   // relative to the .conf file's folder
  Eigen::Vector3d translation;  // t
  Eigen::Quaterniond rotation;  // q = (qx, qy, qz, qw), normalised
};

/// Parses the bmesh lines of a .conf file (camera lines and # comments are ignored).
/// Throws IoError naming the file and line for a malformed line, or when no scan is listed.
std::vector<ScanPlacement> read_scan_placements(const std::filesystem::path& conf);

/// Where a scan point lands in the common frame: p' = R(q)^T p + t, R(q) the rotation matrix of
/// q (the rotation by the conjugate quaternion). The Stanford bunny's scans overlap under this
/// convention; R(q) p + t leaves them apart (a test checks both).
Eigen::Vector3d place_point(const ScanPlacement& placement, const Eigen::Vector3d& p);

/// The rotation part of place_point: R(q)^T.
Eigen::Matrix3d scan_rotation(const ScanPlacement& placement);

/// Reads every scan of a .conf file and merges them in the common frame, in bmesh order.
/// Normals (when every scan has them) are rotated with the points; a `scalar_scan` field holds
/// the 0-based index of each point's scan. Other per-scan scalars are dropped. The scans are
/// read in parallel, on the threads of the caller's TBB task arena (all cores by default; run
/// the call inside a tbb::task_arena to bound them); errors are those of a serial read: the
/// first failing scan in bmesh order is reported. Each scan is read with `options` (the column
/// names of text scans).
PointCloud read_scan_configuration(const std::filesystem::path& conf,
                                   const ReadOptions& options = {});

}  // namespace vbnoise::io
