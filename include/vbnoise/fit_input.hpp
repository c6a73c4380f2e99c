// The input of one local fit: the centre's frame, its radius r and the points in its square
// (method.md §4), and the bell that weighs the fit's estimate at each point (Eq. 27-28).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "vbnoise/local_frame.hpp"
#include "vbnoise/point_index.hpp"

namespace vbnoise {

/// How a centre's neighbourhood is chosen.
struct FitInputOptions {
  int k = 100;                // neighbours that set r: the distance to the k-th nearest (Section 5)
  double sheet_gap = 0.15;    // largest step in height, in units of r, within the centre's sheet
  double ladder_share = 0.0;  // when at least this share of the k neighbours lies off the
                              // centre's sheet on each side, the "sheets" are lines of points:
                              // the frame is the plain PCA of the k neighbours (0: never)
  double sheet_split = 0.0;   // when the sheet's heights about their quadric fall in two groups
                              // whose within-group sum of squares is below this share of the
                              // total, only the centre's group is kept: two walls of a thin
                              // shell too close, or too noisy, for the gap rule (0: never)
};

/// The points one fit sees, and the frame they are seen in.
struct FitInput {
  std::uint32_t centre = 0;            // index of the centre point P
  double radius = 0.0;                 // r, input units
  LocalFrame frame;                    // tangent plane and normal at P
  std::vector<std::uint32_t> members;  // points of the fit, by increasing height
};

/// Reusable buffers of fit_input(), one per thread, to keep allocation off the hot path.
struct FitInputScratch {
  std::vector<std::uint32_t> knn_indices;
  std::vector<double> knn_squared_distances;
  std::vector<std::pair<std::uint32_t, double>> ball;
  std::vector<std::pair<double, std::uint32_t>> heights;  // (z, index) of the square's points
  std::vector<std::uint32_t> sheet;                       // neighbours on the centre's sheet
};

/// The fit input of centre `centre`:
/// - r is the distance to the farthest of its k nearest neighbours (the centre excluded);
/// - the frame comes from those k + 1 points (given normal when `normals` is non-empty); for
///   a PCA normal, neighbours off the centre's sheet (gap rule below) are left out of the PCA,
///   unless other sheets lie on both sides of it (ladder_share): then the frame is their plain
///   PCA;
/// - members are the points whose local (x, y) lies in [-r, r]^2 and |z| <= r, and whose
///   height is reachable from the centre's (z = 0) through the sorted heights of the square's
///   points in steps no larger than sheet_gap * r. A second sheet of the surface (the far
///   side of a thin part) is separated from the centre's by a gap and is left out; the
///   paper's prism, cut at |z| <= r, is sheet_gap = infinity;
/// - with sheet_split > 0, the sheet's heights about its least-squares quadric are cut where
///   the two groups' within-group sum of squares is least (each at least a tenth of the
///   members, and 10); below sheet_split of the total sum of squares, and with the groups'
///   mean heights at least sheet_gap * r apart, only the centre's group stays, twice at most. One
///   Gaussian sheet leaves about 1 - 2 / pi = 0.36; two equal walls t apart with noise sigma leave
///   sigma^2 / (sigma^2 + t^2 / 4), below 0.25 once t > 3.5 sigma.
/// Requires index.points().size() > k.
FitInput fit_input(const PointIndex& index, std::span<const Eigen::Vector3d> normals,
                   std::uint32_t centre, const FitInputOptions& options, FitInputScratch& scratch);

/// The cubic B-spline bell of Eq. 27-28 with support radius r and bell(0) = 1:
/// s = 2 distance / r; (4 - 6 s^2 + 3 s^3) / 4 for s < 1, (2 - s)^3 / 4 for s < 2, else 0.
double bell_weight(double distance, double radius);

/// Local coordinates (x, y, z) of the members of `input`, in member order.
void local_coordinates(std::span<const Eigen::Vector3d> points, const FitInput& input,
                       std::vector<Eigen::Vector3d>& local);

}  // namespace vbnoise
