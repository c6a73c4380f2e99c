// Surface points and normals of a triangle mesh: vertex normals and area-uniform samples,
// the clean inputs of the paper's synthetic noise on meshes (`vbnoise perturb`).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "vbnoise/point_cloud.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise {

/// Twice the area of each triangle of `mesh` (input units squared), i.e. the norm of its
/// unnormalised normal (b - a) x (c - a), in triangle order.
std::vector<double> doubled_triangle_areas(const TriangleMesh& mesh);

/// One unit normal per vertex of `mesh`: the sum of the unnormalised normals (cross products,
/// so weighted by area) of the vertex's incident triangles, normalised. The triangles' winding
/// gives the orientation (counter-clockwise seen from outside: outward). A vertex in no triangle
/// of nonzero area, or whose incident normals cancel, gets the zero vector.
std::vector<Eigen::Vector3d> area_weighted_vertex_normals(const TriangleMesh& mesh);

/// `count` points uniform by area on the triangles of `mesh` (a triangle chosen with
/// probability proportional to its area, then a uniform point in it), each with the unit normal
/// of its triangle. Deterministic in `seed`. Throws std::invalid_argument when `count` > 0 and
/// the mesh has no triangle of nonzero area.
SurfaceSamples sample_triangles(const TriangleMesh& mesh, int count, std::uint64_t seed);

}  // namespace vbnoise
