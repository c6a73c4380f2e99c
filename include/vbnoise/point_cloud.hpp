// The in-memory point set that readers produce and writers consume.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace vbnoise {

/// A named per-point scalar (a PLY vertex property such as scalar_sigma, or a LAS field).
struct ScalarField {
  std::string name;            // property name as in the file
  std::vector<double> values;  // one per point, in point order
};

/// Points in input order, in the file's units.
struct PointCloud {
  std::vector<Eigen::Vector3d> positions;  // x, y, z
  std::vector<Eigen::Vector3d> normals;    // empty, or one (nx, ny, nz) per point
  std::vector<ScalarField> scalars;        // other scalar vertex properties, in file order

  bool has_normals() const { return !normals.empty(); }
  std::size_t size() const { return positions.size(); }
  /// The scalar field named `name`, or nullptr.
  const ScalarField* find_scalar(const std::string& name) const {
    for (const ScalarField& field : scalars) {
      if (field.name == name) return &field;
    }
    return nullptr;
  }
};

/// A triangle mesh: vertices (with their scalars) and triangles as vertex indices.
/// Polygons with more than three corners are split into triangle fans by the readers.
struct TriangleMesh {
  PointCloud vertices;
  std::vector<std::array<int, 3>> triangles;
};

}  // namespace vbnoise
