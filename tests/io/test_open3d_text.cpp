// Open3D's text formats, in files written here exactly as Open3D 0.16 writes them
// (FileXYZN/FileXYZRGB/FilePTS: "%.10f" values; .pts with a "%zu\r\n" count line and "\r\n"
// lines, intensity 0 and uchar colours). python/tests/test_open3d_formats.py reads files that
// Open3D itself wrote, when python3-open3d is installed.
#include <fmt/format.h>

#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

const std::vector<Eigen::Vector3d> kPoints = {{0.5, -1.25, 3.0}, {1e3, 2e-4, -7.125}};

TEST(Open3dText, Xyzn) {
  TempDir dir;
  std::string text;
  for (const auto& p : kPoints) {
    text += fmt::format("{:.10f} {:.10f} {:.10f} {:.10f} {:.10f} {:.10f}\n", p.x(), p.y(), p.z(),
                        0.0, 0.6, 0.8);
  }
  write_text(dir / "a.xyzn", text);
  const PointCloud cloud = io::read_point_cloud(dir / "a.xyzn");
  EXPECT_EQ(cloud.positions, kPoints);
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_EQ(cloud.normals[1], Eigen::Vector3d(0.0, 0.6, 0.8));
  write_text(dir / "b.xyzn", "1 2 3\n");
  expect_read_error(dir / "b.xyzn", "line 1: expected 6 values (x y z nx ny nz), found 3");
}

TEST(Open3dText, XyzrgbColoursBecomeUchar) {
  TempDir dir;
  std::string text;
  for (const auto& p : kPoints) {
    text += fmt::format("{:.10f} {:.10f} {:.10f} {:.10f} {:.10f} {:.10f}\n", p.x(), p.y(), p.z(),
                        1.0, 0.5, 0.0);
  }
  write_text(dir / "a.xyzrgb", text);
  const PointCloud cloud = io::read_point_cloud(dir / "a.xyzrgb");
  EXPECT_EQ(cloud.positions, kPoints);
  EXPECT_FALSE(cloud.has_normals());
  ASSERT_NE(cloud.find_scalar("red"), nullptr);
  EXPECT_EQ(cloud.find_scalar("red")->values, std::vector<double>(2, 255.0));
  EXPECT_EQ(cloud.find_scalar("green")->values, std::vector<double>(2, 128.0));
  EXPECT_EQ(cloud.find_scalar("blue")->type, ScalarType::uint8);
}

TEST(Open3dText, PtsWithCountLine) {
  TempDir dir;
  std::string plain = fmt::format("{}\r\n", kPoints.size()), coloured = plain;
  for (const auto& p : kPoints) {
    plain += fmt::format("{:.10f} {:.10f} {:.10f}\r\n", p.x(), p.y(), p.z());
    coloured += fmt::format("{:.10f} {:.10f} {:.10f} {:.10f} {} {} {}\r\n", p.x(), p.y(), p.z(),
                            0.0, 255, 128, 0);
  }
  write_text(dir / "plain.pts", plain);
  write_text(dir / "coloured.pts", coloured);
  EXPECT_EQ(io::read_point_cloud(dir / "plain.pts").positions, kPoints);
  const PointCloud cloud = io::read_point_cloud(dir / "coloured.pts");
  EXPECT_EQ(cloud.positions, kPoints);
  ASSERT_EQ(cloud.scalars.size(), 4u);
  EXPECT_EQ(cloud.scalars[0].name, "intensity");
  EXPECT_EQ(cloud.find_scalar("green")->values, std::vector<double>(2, 128.0));
  write_text(dir / "short.pts", "3\n1 2 3\n4 5 6\n");
  expect_read_error(dir / "short.pts",
                    "line 1: the count line declares 3 points, found 2 up to the end of the file");
}

TEST(Open3dText, PtsOfSeveralScansAsCycloneExportsThem) {
  // Each scan has its own count line; they were refused ("expected 3, 4, 6 or 7 values").
  TempDir dir;
  write_text(dir / "scans.pts", "2\n1 2 3 10 255 0 0\n4 5 6 11 0 255 0\n0\n1\n7 8 9 12 0 0 255\n");
  const PointCloud cloud = io::read_point_cloud(dir / "scans.pts");
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(cloud.find_scalar("intensity")->values, (std::vector<double>{10, 11, 12}));
  EXPECT_EQ(cloud.find_scalar("blue")->values, (std::vector<double>{0, 0, 255}));
  // Every scan must hold what its count line declares; the line named is that count line's.
  write_text(dir / "long.pts", "1\n1 2 3\n2\n4 5 6\n7 8 9\n1 2 3\n");
  expect_read_error(dir / "long.pts",
                    "line 3: the count line declares 2 points, found 3 up to the end of the file");
  write_text(dir / "first.pts", "2\n1 2 3\n1\n4 5 6\n");
  expect_read_error(
      dir / "first.pts",
      "line 1: the count line declares 2 points, found 1 up to the count line on line 3");
  // An integer alone inside a scan starts another: the error names both count lines.
  write_text(dir / "mid.pts", "3\n1 2 3\n4\n7 8 9\n");
  expect_read_error(dir / "mid.pts",
                    "line 1: the count line declares 3 points, found 1 up to the count line on "
                    "line 3");
  // A count line only starts a scan in a file that starts with one.
  write_text(dir / "late.pts", "1 2 3\n1\n4 5 6\n");
  expect_read_error(dir / "late.pts", "line 2: expected 3 values as on line 1, found 1");
}

}  // namespace
}  // namespace vbnoise::test
