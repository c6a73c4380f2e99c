// Vertex normals and area-uniform samples of triangle meshes (vbnoise/mesh_sampling.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "vbnoise/mesh_sampling.hpp"

namespace vbnoise {
namespace {

TriangleMesh mesh_of(std::vector<Eigen::Vector3d> vertices,
                     std::vector<std::array<int, 3>> triangles) {
  TriangleMesh mesh;
  mesh.vertices.positions = std::move(vertices);
  mesh.triangles = std::move(triangles);
  return mesh;
}

Eigen::Vector3d centroid(const TriangleMesh& mesh) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : mesh.vertices.positions) sum += p;
  return sum / static_cast<double>(mesh.vertices.size());
}

Eigen::Vector3d face_normal(const TriangleMesh& mesh, const std::array<int, 3>& t) {
  const auto& p = mesh.vertices.positions;
  return (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
}

/// Reorders each triangle of a convex mesh counter-clockwise seen from outside (the fixture's
/// winding, by construction).
TriangleMesh wound_outward(TriangleMesh mesh) {
  const Eigen::Vector3d centre = centroid(mesh);
  for (std::array<int, 3>& t : mesh.triangles) {
    const Eigen::Vector3d middle = (mesh.vertices.positions[t[0]] + mesh.vertices.positions[t[1]] +
                                    mesh.vertices.positions[t[2]]) /
                                   3.0;
    if (face_normal(mesh, t).dot(middle - centre) < 0.0) std::swap(t[1], t[2]);
  }
  return mesh;
}

/// The unit cube with hand-wound faces (two triangles each, counter-clockwise from outside).
TriangleMesh cube() {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) v.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  return mesh_of(v, {{0, 2, 3},
                     {0, 3, 1},
                     {4, 5, 7},
                     {4, 7, 6},
                     {0, 1, 5},
                     {0, 5, 4},
                     {2, 6, 7},
                     {2, 7, 3},
                     {0, 4, 6},
                     {0, 6, 2},
                     {1, 3, 7},
                     {1, 7, 5}});
}

TriangleMesh tetrahedron() {
  return wound_outward(mesh_of({{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}},
                               {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}));
}

TriangleMesh octahedron() {
  return wound_outward(mesh_of(
      {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}},
      {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {0, 2, 5}, {2, 1, 5}, {1, 3, 5}, {3, 0, 5}}));
}

void expect_unit_and_outward(const TriangleMesh& mesh, const char* name) {
  const Eigen::Vector3d centre = centroid(mesh);
  const std::vector<Eigen::Vector3d> normals = area_weighted_vertex_normals(mesh);
  ASSERT_EQ(normals.size(), mesh.vertices.size()) << name;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    EXPECT_NEAR(normals[i].norm(), 1.0, 1e-12) << name << " vertex " << i;
    EXPECT_GT(normals[i].dot(mesh.vertices.positions[i] - centre), 0.0) << name << " vertex " << i;
  }
}

TEST(MeshSampling, CubeFixtureIsWoundOutward) {
  const TriangleMesh mesh = cube();
  const Eigen::Vector3d centre = centroid(mesh);
  for (const auto& t : mesh.triangles) {
    EXPECT_GT(face_normal(mesh, t).dot(mesh.vertices.positions[t[0]] - centre), 0.0);
  }
}

TEST(MeshSampling, VertexNormalsAreUnitAndOutward) {
  expect_unit_and_outward(cube(), "cube");
  expect_unit_and_outward(tetrahedron(), "tetrahedron");
  expect_unit_and_outward(octahedron(), "octahedron");
}

TEST(MeshSampling, SymmetricVertexNormalsPointAlongTheVertex) {
  for (const TriangleMesh& mesh : {tetrahedron(), octahedron()}) {
    const std::vector<Eigen::Vector3d> normals = area_weighted_vertex_normals(mesh);
    for (std::size_t i = 0; i < normals.size(); ++i) {
      EXPECT_NEAR(normals[i].dot(mesh.vertices.positions[i].normalized()), 1.0, 1e-12);
    }
  }
  // The cube's corner 0 touches two triangles of each of its three faces: (-1, -1, -1) / sqrt 3.
  const Eigen::Vector3d corner = area_weighted_vertex_normals(cube())[0];
  EXPECT_NEAR((corner - Eigen::Vector3d(-1, -1, -1).normalized()).norm(), 0.0, 1e-12);
}

TEST(MeshSampling, NormalsAreWeightedByArea) {
  // Vertex 0 is shared by a triangle of area 2 facing +z and one of area 0.5 facing +x.
  const TriangleMesh mesh =
      mesh_of({{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 1, 2}, {0, 3, 4}});
  const Eigen::Vector3d n = area_weighted_vertex_normals(mesh)[0];
  EXPECT_NEAR((n - Eigen::Vector3d(0.5, 0, 2).normalized()).norm(), 0.0, 1e-12);
}

TEST(MeshSampling, VertexInNoTriangleGetsZero) {
  const TriangleMesh mesh = mesh_of({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}}, {{0, 1, 2}});
  EXPECT_EQ(area_weighted_vertex_normals(mesh)[3], Eigen::Vector3d::Zero());
}

TEST(MeshSampling, DoubledAreas) {
  const std::vector<double> areas = doubled_triangle_areas(cube());
  ASSERT_EQ(areas.size(), 12u);
  for (double a : areas) EXPECT_NEAR(a, 1.0, 1e-15);
}

/// Triangle A (area 1, z = 0, normal +z) and triangle B (area 3, z = 5, wound to face -z).
TriangleMesh two_triangles() {
  return mesh_of({{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 5}, {3, 0, 5}, {0, 2, 5}},
                 {{0, 1, 2}, {3, 5, 4}});
}

TEST(MeshSampling, SamplesLieOnTheirTriangleWithItsNormal) {
  const SurfaceSamples samples = sample_triangles(two_triangles(), 5000, 7);
  ASSERT_EQ(samples.positions.size(), 5000u);
  ASSERT_EQ(samples.normals.size(), 5000u);
  for (std::size_t i = 0; i < samples.positions.size(); ++i) {
    const Eigen::Vector3d& p = samples.positions[i];
    const bool on_a = p.z() == 0.0;
    ASSERT_TRUE(on_a || std::abs(p.z() - 5.0) < 1e-12) << i;
    EXPECT_GE(p.x(), -1e-12);
    EXPECT_GE(p.y(), -1e-12);
    EXPECT_LE(on_a ? p.x() / 2 + p.y() : p.x() / 3 + p.y() / 2, 1.0 + 1e-12) << i;
    EXPECT_EQ(samples.normals[i], Eigen::Vector3d(0, 0, on_a ? 1 : -1)) << i;
  }
}

TEST(MeshSampling, TrianglesGetSamplesInProportionToArea) {
  const int count = 40000;
  const SurfaceSamples samples = sample_triangles(two_triangles(), count, 11);
  int on_a = 0;
  for (const Eigen::Vector3d& p : samples.positions) on_a += p.z() == 0.0;
  const double expected = count * 0.25, sd = std::sqrt(count * 0.25 * 0.75);
  EXPECT_NEAR(on_a, expected, 5 * sd);
}

TEST(MeshSampling, SamplesAreUniformInsideATriangle) {
  // The midpoints split triangle (0,0) (1,0) (0,1) into four of equal area: chi-square, 3 dof.
  const TriangleMesh mesh = mesh_of({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  const int count = 20000;
  std::array<int, 4> cells{};
  for (const Eigen::Vector3d& p : sample_triangles(mesh, count, 3).positions) {
    const int cell = p.x() > 0.5 ? 1 : p.y() > 0.5 ? 2 : p.x() + p.y() < 0.5 ? 0 : 3;
    ++cells[cell];
  }
  double chi_square = 0.0;
  for (int c : cells) chi_square += (c - count / 4.0) * (c - count / 4.0) / (count / 4.0);
  EXPECT_LT(chi_square, 16.27);  // p = 0.001
}

TEST(MeshSampling, DeterministicInTheSeed) {
  const TriangleMesh mesh = octahedron();
  const SurfaceSamples a = sample_triangles(mesh, 500, 42);
  const SurfaceSamples b = sample_triangles(mesh, 500, 42);
  const SurfaceSamples c = sample_triangles(mesh, 500, 43);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_NE(a.positions, c.positions);
}

TEST(MeshSampling, ZeroAreaTrianglesAreNeverSampled) {
  const TriangleMesh mesh =
      mesh_of({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 1, 3}, {1, 2, 0}});
  for (const Eigen::Vector3d& n : sample_triangles(mesh, 2000, 5).normals) {
    EXPECT_EQ(n, Eigen::Vector3d(0, 0, 1));
  }
}

TEST(MeshSampling, NothingToSampleIsAnError) {
  const TriangleMesh flat = mesh_of({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});
  EXPECT_THROW(sample_triangles(flat, 10, 1), std::invalid_argument);
  EXPECT_THROW(sample_triangles(TriangleMesh{}, 10, 1), std::invalid_argument);
  EXPECT_TRUE(sample_triangles(flat, 0, 1).positions.empty());
}

}  // namespace
}  // namespace vbnoise
