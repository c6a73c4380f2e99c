#include "vbnoise/mesh_sampling.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace vbnoise {
namespace {

/// The unnormalised normal (b - a) x (c - a) of triangle `t`: its length is twice the area.
Eigen::Vector3d doubled_area_normal(const TriangleMesh& mesh, const std::array<int, 3>& t) {
  const std::vector<Eigen::Vector3d>& p = mesh.vertices.positions;
  return (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
}

/// Running sums of the triangle areas, for choosing a triangle by area with a binary search.
std::vector<double> cumulative_areas(const TriangleMesh& mesh) {
  std::vector<double> cumulative = doubled_triangle_areas(mesh);
  for (std::size_t i = 1; i < cumulative.size(); ++i) cumulative[i] += cumulative[i - 1];
  return cumulative;
}

/// A uniform point of the triangle (a, b, c) from two uniform numbers u, v in [0, 1):
/// the square is folded onto the triangle (parallelogram reflection), which keeps uniformity.
Eigen::Vector3d point_in_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c, double u, double v) {
  if (u + v > 1.0) {
    u = 1.0 - u;
    v = 1.0 - v;
  }
  return a + u * (b - a) + v * (c - a);
}

}  // namespace

std::vector<double> doubled_triangle_areas(const TriangleMesh& mesh) {
  std::vector<double> areas;
  areas.reserve(mesh.triangles.size());
  for (const std::array<int, 3>& t : mesh.triangles) {
    areas.push_back(doubled_area_normal(mesh, t).norm());
  }
  return areas;
}

std::vector<Eigen::Vector3d> area_weighted_vertex_normals(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> normals(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const std::array<int, 3>& t : mesh.triangles) {
    const Eigen::Vector3d n = doubled_area_normal(mesh, t);
    for (int corner : t) normals[corner] += n;
  }
  for (Eigen::Vector3d& n : normals) {
    const double length = n.norm();
    n = length > 0.0 && std::isfinite(length) ? Eigen::Vector3d(n / length)
                                              : Eigen::Vector3d::Zero();
  }
  return normals;
}

SurfaceSamples sample_triangles(const TriangleMesh& mesh, int count, std::uint64_t seed) {
  SurfaceSamples samples;
  if (count <= 0) return samples;
  const std::vector<double> cumulative = cumulative_areas(mesh);
  const double total = cumulative.empty() ? 0.0 : cumulative.back();
  if (!(total > 0.0) || !std::isfinite(total)) {
    throw std::invalid_argument("the mesh has no triangle of nonzero area to sample");
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  samples.positions.reserve(count);
  samples.normals.reserve(count);
  const std::vector<Eigen::Vector3d>& p = mesh.vertices.positions;
  for (int i = 0; i < count; ++i) {
    const double target = uniform(rng) * total;
    // upper_bound skips zero-area triangles; when round-off gives target == total, the last
    // triangle of nonzero area is the first whose running sum reaches the total.
    auto found = std::upper_bound(cumulative.begin(), cumulative.end(), target);
    if (found == cumulative.end()) found = std::lower_bound(cumulative.begin(), found, total);
    const auto index = static_cast<std::size_t>(found - cumulative.begin());
    const std::array<int, 3>& t = mesh.triangles[index];
    const double u = uniform(rng), v = uniform(rng);
    samples.positions.push_back(point_in_triangle(p[t[0]], p[t[1]], p[t[2]], u, v));
    samples.normals.push_back(doubled_area_normal(mesh, t).normalized());
  }
  return samples;
}

}  // namespace vbnoise
