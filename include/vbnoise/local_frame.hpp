// Local frames: the tangent plane and normal at a centre point (method.md §4).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>

namespace vbnoise {

/// An orthonormal frame at `origin`: x, y span the tangent plane, z is the normal.
/// Local coordinates are axes * (p - origin), so heights are measured along the normal.
struct LocalFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // rows: tangent x, tangent y, normal

  Eigen::Vector3d to_local(const Eigen::Vector3d& p) const { return axes * (p - origin); }
  Eigen::Vector3d normal() const { return axes.row(2).transpose(); }
};

/// True when local_frame takes `normal` as given: finite, not zero, and of a length that a
/// double holds (else it takes PCA's).
bool usable_normal(const Eigen::Vector3d& normal);

/// Whether any of `normals` is usable, so that a frame may take one of them (the summary's
/// "normals: given" says so only then: a file of zero normals reads "pca").
bool any_usable_normal(std::span<const Eigen::Vector3d> normals);

/// The unit normal alone: the direction of least variance of `points[neighbours]`, sign
/// arbitrary. Cheaper than local_frame when the tangent axes are not needed.
Eigen::Vector3d pca_normal(std::span<const Eigen::Vector3d> points,
                           std::span<const std::uint32_t> neighbours,
                           const Eigen::Vector3d& centre);

/// The frame at `centre` from its neighbours `points[neighbours]`.
///
/// Normal: `given_normal` when non-null and usable_normal (normalised here), else the direction
/// of least variance of the neighbours (PCA of their covariance about their mean).
/// In-plane axes: x is the direction of largest variance of the neighbours projected onto the
/// tangent plane, y = normal x x. Deriving them from the data makes the estimate follow a
/// rotation of the whole cloud; the remaining sign choices (of x, and of the normal) are
/// symmetries of the square [-r, r]^2 and of the height-field prior, so they change nothing
/// beyond round-off.
LocalFrame local_frame(std::span<const Eigen::Vector3d> points,
                       std::span<const std::uint32_t> neighbours, const Eigen::Vector3d& centre,
                       const Eigen::Vector3d* given_normal);

}  // namespace vbnoise
