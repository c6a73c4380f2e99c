// The dispatcher: extensions, missing / unreadable / empty files, and what read_mesh accepts.
#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

using io::read_mesh;
using io::read_point_cloud;

TEST(PointIo, MissingFile) {
  TempDir dir;
  expect_read_error(dir / "absent.ply", "no such file");
  expect_read_error(dir / "absent.xyz", "no such file");
  expect_mesh_error(dir / "absent.off", "no such file");
}

TEST(PointIo, FolderCannotBeOpened) {
  TempDir dir;
  std::filesystem::create_directory(dir / "folder.ply");
  expect_read_error(dir / "folder.ply", "cannot open");
}

TEST(PointIo, EmptyFileContainsNoPoints) {
  TempDir dir;
  for (const char* name : {"empty.ply", "empty.xyz", "empty.off", "empty.las", "empty.csv"}) {
    write_text(dir / name, "");
    expect_read_error(dir / name, "contains no points");
  }
  expect_mesh_error(dir / "empty.off", "contains no points");
}

TEST(PointIo, UnknownExtensionListsTheSupportedOnes) {
  TempDir dir;
  write_text(dir / "points.stl", "solid\n");
  expect_read_error(dir / "points.stl", "unknown extension '.stl' (supported: .ply .xyz .txt");
  expect_read_error(dir / "points.stl", ".las");
  write_text(dir / "README", "1 2 3\n");
  expect_read_error(dir / "README", "no file extension");
  // The extension is checked before the file is opened.
  expect_read_error(dir / "absent.obj", "unknown extension '.obj'");
}

TEST(PointIo, ExtensionsAreCaseInsensitive) {
  TempDir dir;
  write_text(dir / "A.PLY",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n");
  write_text(dir / "B.Off", "OFF\n1 0 0\n4 5 6\n");
  EXPECT_EQ(read_point_cloud(dir / "A.PLY").positions.at(0), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(read_point_cloud(dir / "B.Off").positions.at(0), Eigen::Vector3d(4, 5, 6));
  EXPECT_TRUE(read_mesh(dir / "B.Off").triangles.empty());
}

TEST(PointIo, MeshesOnlyFromPlyAndOff) {
  TempDir dir;
  write_text(dir / "points.xyz", "1 2 3\n");
  expect_mesh_error(dir / "points.xyz", "cannot read a mesh from '.xyz' (supported: .ply .off)");
  expect_mesh_error(dir / "points.las", "cannot read a mesh from '.las'");
}

TEST(PointIo, LazIsRefusedByName) {
  TempDir dir;
  write_text(dir / "scan.laz", "LASF");
  expect_read_error(dir / "scan.laz", "compressed LAZ is not supported");
}

}  // namespace
}  // namespace vbnoise::test
