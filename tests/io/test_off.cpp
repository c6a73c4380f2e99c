// OFF reader: vertices, NOFF normals, COFF colours, faces as fans, comments, errors, and the
// elephant mesh when present.
#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

using io::read_mesh;
using io::read_point_cloud;
using ::testing::ElementsAre;
using Triangle = std::array<int, 3>;

std::filesystem::path write_off(const TempDir& dir, const std::string& name,
                                const std::string& content) {
  const auto path = dir / name;
  write_text(path, content);
  return path;
}

const std::string kSquare =
    "OFF\n"
    "# a unit square and an apex\n"
    "5 3 0\n"
    "\n"
    "0 0 0\n1 0 0\n1 1 0  # third\n0 1 0\n0.5 0.5 1e-3\n"
    "3 0 1 4\n"
    "4 0 1 2 3\n"
    "5 0 1 2 3 4 255 0 0\n";

TEST(OffReader, ReadsVerticesAndFanTriangulatesFaces) {
  TempDir dir;
  const auto path = write_off(dir, "square.off", kSquare);
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 5u);
  EXPECT_FALSE(cloud.has_normals());
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3d(1, 1, 0));
  EXPECT_EQ(cloud.positions[4], Eigen::Vector3d(0.5, 0.5, 1e-3));

  const TriangleMesh mesh = read_mesh(path);
  EXPECT_EQ(mesh.vertices.positions, cloud.positions);
  EXPECT_THAT(mesh.triangles, ElementsAre(Triangle{0, 1, 4}, Triangle{0, 1, 2}, Triangle{0, 2, 3},
                                          Triangle{0, 1, 2}, Triangle{0, 2, 3}, Triangle{0, 3, 4}));
}

TEST(OffReader, CountsOnTheKeywordLineAndCrlf) {
  TempDir dir;
  const auto path =
      write_off(dir, "inline.OFF", "OFF 3 1 3\r\n0 0 0\r\n2 0 0\r\n0 2 0\r\n3 2 1 0\r\n");
  const TriangleMesh mesh = read_mesh(path);
  EXPECT_EQ(mesh.vertices.positions[1], Eigen::Vector3d(2, 0, 0));
  EXPECT_THAT(mesh.triangles, ElementsAre(Triangle{2, 1, 0}));
}

TEST(OffReader, ReadsModelNetCountsGluedToTheKeyword) {
  // ModelNet40 writes "OFF12636 8652 0": the keyword had been called missing.
  TempDir dir;
  const TriangleMesh mesh =
      read_mesh(write_off(dir, "glued.off", "OFF3 1 0\n0 0 0\n2 0 0\n0 2 0\n3 2 1 0\n"));
  EXPECT_EQ(mesh.vertices.positions[1], Eigen::Vector3d(2, 0, 0));
  EXPECT_THAT(mesh.triangles, ElementsAre(Triangle{2, 1, 0}));
  const PointCloud coloured =
      read_point_cloud(write_off(dir, "coff.off", "COFF2 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n"));
  ASSERT_EQ(coloured.size(), 2u);
  EXPECT_EQ(coloured.positions[1], Eigen::Vector3d(1, 0, 0));
  expect_read_error(write_off(dir, "word.off", "OFFx 1 0\n0 0 0\n"), "missing the OFF keyword");
}

TEST(OffReader, CountsMayContinueOnTheNextLines) {
  // The glued vertex count, the face count on the next line; or one count a line. They had been
  // refused ("expected the counts").
  TempDir dir;
  for (const char* head : {"OFF3\n1 0\n", "OFF\n3\n1\n", "OFF 3\n# faces\n1\n"}) {
    const TriangleMesh mesh = read_mesh(
        write_off(dir, "split.off", std::string(head) + "0 0 0\n2 0 0\n0 2 0\n3 2 1 0\n"));
    EXPECT_EQ(mesh.vertices.positions[1], Eigen::Vector3d(2, 0, 0)) << head;
    EXPECT_THAT(mesh.triangles, ElementsAre(Triangle{2, 1, 0})) << head;
  }
  // A vertex line cannot complete the counts: four values are no counts line.
  expect_read_error(write_off(dir, "short.off", "OFF 3\n0 0 0\n2 0 0\n0 2 0\n"),
                    "expected the counts");
  expect_read_error(write_off(dir, "none.off", "OFF 3\n"), "missing the face count");
}

TEST(OffReader, ReadsNoffNormalsAndCoffColours) {
  TempDir dir;
  const PointCloud normals =
      read_point_cloud(write_off(dir, "n.off", "NOFF\n2 0\n1 2 3 0 0 1\n4 5 6 0.6 0.8 0\n"));
  ASSERT_TRUE(normals.has_normals());
  EXPECT_EQ(normals.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(normals.normals[1], Eigen::Vector3d(0.6, 0.8, 0));

  // MeshLab's 0-255 integers with alpha; Geomview's floats in [0, 1], scaled. They had been
  // dropped, silently.
  const PointCloud colours = read_point_cloud(
      write_off(dir, "c.off", "COFF\n2 0 0\n1 2 3 255 128 0 255\n4 5 6 1 0 0 200\n"));
  EXPECT_FALSE(colours.has_normals());
  EXPECT_EQ(colours.positions[0], Eigen::Vector3d(1, 2, 3));
  ASSERT_EQ(colours.scalars.size(), 4u);
  EXPECT_EQ(colours.scalars[0].name, "red");
  EXPECT_EQ(colours.scalars[0].type, ScalarType::uint8);
  EXPECT_EQ(colours.scalars[0].values, (std::vector<double>{255, 1}));
  EXPECT_EQ(colours.scalars[3].name, "alpha");
  EXPECT_EQ(colours.scalars[3].values, (std::vector<double>{255, 200}));
  const PointCloud unit =
      read_point_cloud(write_off(dir, "u.off", "COFF\n2 0 0\n0 0 0 1 0.5 0\n1 1 1 0 0 1\n"));
  ASSERT_EQ(unit.scalars.size(), 3u);
  EXPECT_EQ(unit.scalars[0].values, (std::vector<double>{255, 0}));
  EXPECT_EQ(unit.scalars[1].values, (std::vector<double>{128, 0}));  // 127.5 rounded
  EXPECT_EQ(unit.scalars[2].values, (std::vector<double>{0, 255}));

  // Position, normal, colour, then the texture's s t.
  const PointCloud both =
      read_point_cloud(write_off(dir, "cn.off", "STCNOFF\n1 0 0\n1 2 3 0 1 0 9 9 9 1 0.5 0.5\n"));
  EXPECT_EQ(both.normals[0], Eigen::Vector3d(0, 1, 0));
  ASSERT_EQ(both.scalars.size(), 4u);
  EXPECT_EQ(both.scalars[2].values, (std::vector<double>{9}));
  EXPECT_EQ(both.scalars[3].values, (std::vector<double>{1}));

  // A UTF-8 byte order mark first, as Windows tools write it.
  EXPECT_EQ(read_point_cloud(write_off(dir, "bom.off", "\xEF\xBB\xBFOFF\n1 0 0\n1 2 3\n")).size(),
            1u);
}

TEST(OffReaderErrors, HeaderAndVertices) {
  TempDir dir;
  expect_read_error(write_off(dir, "nokey.off", "3 1 0\n0 0 0\n"), "missing the OFF keyword");
  expect_read_error(write_off(dir, "4d.off", "4OFF\n1 0 0\n0 0 0 1\n"),
                    "unsupported OFF variant '4OFF'");
  expect_read_error(write_off(dir, "ndim.off", "nOFF\n3\n1 0 0\n0 0 0\n"),
                    "unsupported OFF variant");
  expect_read_error(write_off(dir, "bin.off", "OFF BINARY\n"), "binary OFF is not supported");
  expect_read_error(write_off(dir, "nocounts.off", "OFF\n# only a comment\n"),
                    "missing the counts line");
  expect_read_error(write_off(dir, "badcount.off", "OFF\n3 x 0\n"), "line 2: bad face count 'x'");
  expect_read_error(write_off(dir, "negcount.off", "OFF\n-3 0 0\n"), "negative vertex count");
  expect_read_error(write_off(dir, "short.off", "OFF\n3 0 0\n0 0 0\n1 1 1\n"),
                    "truncated: expected 3 vertices, found 2");
  expect_read_error(write_off(dir, "twovalues.off", "OFF\n2 0 0\n0 0 0\n1 1\n"),
                    "line 4: expected 3 values at vertex 1, found 2");
  expect_read_error(write_off(dir, "noffshort.off", "NOFF\n1 0 0\n0 0 0\n"),
                    "expected 6 values at vertex 0, found 3");
  expect_read_error(write_off(dir, "word.off", "OFF\n2 0 0\n0 0 0\n1 one 1\n"),
                    "line 4: non-number 'one'");
  expect_read_error(write_off(dir, "nan.off", "OFF\n2 0 0\n0 0 0\n1 nan 1\n"),
                    "non-finite coordinate at vertex 1");
  expect_read_error(write_off(dir, "zero.off", "OFF\n0 0 0\n"), "contains no points");
  expect_read_error(write_off(dir, "nocolour.off", "COFF\n1 0 0\n0 0 0\n"),
                    "line 3: expected 3 or 4 colour values at vertex 0 (COFF), found 0");
  expect_read_error(write_off(dir, "mixed.off", "COFF\n2 0 0\n0 0 0 1 1 1\n0 0 0 1 1 1 1\n"),
                    "line 4: expected 3 colour values at vertex 1 (COFF), found 4");
  expect_read_error(write_off(dir, "bright.off", "COFF\n1 0 0\n0 0 0 1 256 1\n"),
                    "colour value '256' at vertex 0 is outside [0, 1] and 0-255");
}

TEST(OffReaderErrors, Faces) {
  TempDir dir;
  const std::string head = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
  expect_mesh_error(write_off(dir, "range.off", head + "3 0 1 3\n"),
                    "line 6: face 0: vertex index 3 out of range (3 vertices)");
  expect_mesh_error(write_off(dir, "neg.off", head + "3 0 -1 2\n"), "vertex index -1 out of range");
  expect_mesh_error(write_off(dir, "two.off", head + "2 0 1\n"), "face 0 has 2 vertices");
  expect_mesh_error(write_off(dir, "few.off", head + "4 0 1 2\n"),
                    "face 0 lists 3 of its 4 vertices");
  expect_mesh_error(write_off(dir, "nofaces.off", head), "truncated: expected 1 faces, found 0");
  expect_mesh_error(write_off(dir, "float.off", head + "3 0 1.0 2\n"), "bad vertex index '1.0'");
  expect_mesh_error(write_off(dir, "after.off", head + "3 0 1 2\n3 2 1 0\n"),
                    "line 7: data after the last of the 1 faces that the counts declare");
  // The point reader checks the faces too: one verdict per file.
  expect_read_error(dir / "range.off", "line 6: face 0: vertex index 3 out of range");
  expect_read_error(dir / "nofaces.off", "truncated: expected 1 faces, found 0");
  expect_read_error(dir / "after.off", "data after the last of the 1 faces");
  EXPECT_EQ(read_point_cloud(write_off(dir, "fine.off", head + "3 0 1 2  # a face\n\n")).size(),
            3u);
}

TEST(OffReaderErrors, CountsThatDisagreeWithTheData) {
  // Counts one off either way: the first face read as a vertex, or the last vertex dropped.
  TempDir dir;
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n";
  expect_read_error(write_off(dir, "many.off", "OFF\n5 2 0\n" + body),
                    "truncated: expected 2 faces, found 1 (from vertex 4 on line 7, the vertices "
                    "read as faces: do the counts declare too many vertices?)");
  // COFF and NOFF fail at the first face, with the same hint; a last vertex of integers that is
  // no face gets none.
  expect_read_error(
      write_off(dir, "manyc.off", "COFF\n4 1 0\n0 0 0 1 0 0\n1 0 0 1 0 0\n0 1 0 1 0 0\n3 0 1 2\n"),
      "line 6: expected 3 colour values at vertex 3 (COFF), found 1 (from vertex 3 "
      "on line 6, the vertices read as faces");
  expect_read_error(
      write_off(dir, "manyn.off", "NOFF\n4 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n"),
      "line 6: expected 6 values at vertex 3, found 4 (from vertex 3 on line 6");
  // Far too many: every face read as a vertex, and the vertices run out.
  expect_read_error(write_off(dir, "far.off", "OFF\n12 2 0\n" + body),
                    "truncated: expected 12 vertices, found 6 (from vertex 4 on line 7, the "
                    "vertices read as faces");
  // Integer COFF vertices that look like faces, and faces that are really missing: no hint.
  const auto integers = write_off(dir, "integers.off",
                                  "COFF\n3 2 0\n3 1 2 0 0 9\n3 0 1 0 9 0\n3 2 1 9 0 0\n3 0 1 2\n");
  EXPECT_THAT(io_error_of([&] { io::read_point_cloud(integers); }),
              ::testing::Not(::testing::HasSubstr("too many vertices")));
  const std::string no_face = "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
  const auto plain = write_off(dir, "plain.off", no_face);
  const std::string message = io_error_of([&] { io::read_point_cloud(plain); });
  EXPECT_THAT(message, ::testing::HasSubstr("truncated: expected 1 faces, found 0"));
  EXPECT_THAT(message, ::testing::Not(::testing::HasSubstr("too many vertices")));
  expect_read_error(write_off(dir, "few.off", "OFF\n3 2 0\n" + body),
                    "line 6: face 0 has 0 vertices, at least 3 needed (do the counts declare "
                    "too few vertices?)");
  expect_read_error(write_off(dir, "fewfloat.off", "OFF\n3 2 0\n0 0 0\n0 0 0\n0 0 0\n0.5 0 0\n"),
                    "line 6: bad face size '0.5' (do the counts declare too few vertices?)");
  expect_read_error(write_off(dir, "faces.off", "OFF\n4 1 0\n" + body),
                    "line 8: data after the last of the 1 faces that the counts declare");
}

TEST(OffRealData, ReadsElephantMesh) {
  const auto path = shared_file("meshes/elephant.off");
  if (path.empty()) GTEST_SKIP() << "../shared/data/meshes/elephant.off is absent";
  const TriangleMesh mesh = read_mesh(path);
  ASSERT_EQ(mesh.vertices.size(), 2775u);
  EXPECT_EQ(mesh.triangles.size(), 5558u);
  EXPECT_EQ(mesh.vertices.positions[0], Eigen::Vector3d(0.262933, 0.102269, 0.138247));
  EXPECT_EQ(mesh.triangles[0], (Triangle{575, 1215, 1225}));
  std::vector<int> uses(mesh.vertices.size(), 0);
  for (const Triangle& triangle : mesh.triangles) {
    for (int index : triangle) ++uses.at(index);
  }
  // Every vertex of the elephant belongs to some triangle.
  EXPECT_EQ(std::count(uses.begin(), uses.end(), 0), 0);
  EXPECT_EQ(read_point_cloud(path).size(), 2775u);
}

}  // namespace
}  // namespace vbnoise::test
