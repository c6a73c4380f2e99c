// write_ply: exact round trips, the byte layout, atomic replacement, and refusals that leave
// nothing behind.
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>

#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

using io::read_point_cloud;
using io::write_ply;

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::vector<std::string> folder_entries(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

PointCloud sample_cloud(bool with_normals, bool with_scalars) {
  PointCloud cloud;
  cloud.positions = {{0.1, -0.2, 1e-300},
                     {std::numbers::pi, -123456.789012345, 5.5e5 + 1e-7},
                     {-0.0, 4.2e6 + 0.123456789, std::nextafter(1.0, 2.0)}};
  if (with_normals) cloud.normals = {{0, 0, 1}, {0.6, 0.8, 0}, {0.1, 0.2, 0.3}};
  if (with_scalars) {
    cloud.scalars = {{"scalar_sigma", {0.5, 0.1, 1e-5}}, {"label", {1, 2, 3}}};
  }
  return cloud;
}

TEST(WritePly, RoundTripsDoublesExactlyAndFloatsAsFloats) {
  TempDir dir;
  const auto path = dir / "out.ply";
  const PointCloud cloud = sample_cloud(true, true);
  write_ply(path, cloud);
  const PointCloud back = read_point_cloud(path);
  ASSERT_EQ(back.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(back.positions[i], cloud.positions[i]) << i;  // bit-exact doubles
    EXPECT_EQ(back.normals[i], cloud.normals[i].cast<float>().cast<double>()) << i;
  }
  EXPECT_TRUE(std::signbit(back.positions[2].x()));
  ASSERT_EQ(back.scalars.size(), 2u);
  EXPECT_EQ(back.scalars[0].name, "scalar_sigma");
  EXPECT_EQ(back.scalars[1].name, "label");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(back.scalars[0].values[i], static_cast<float>(cloud.scalars[0].values[i]));
    EXPECT_EQ(back.scalars[1].values[i], cloud.scalars[1].values[i]);
  }
}

TEST(WritePly, WritesTheDocumentedLayout) {
  TempDir dir;
  const auto path = dir / "layout.ply";
  write_ply(path, sample_cloud(true, true));
  const std::string expected_header =
      "ply\nformat binary_little_endian 1.0\ncomment written by vbnoise\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty double z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property float scalar_sigma\nproperty float label\nend_header\n";
  const std::string bytes = read_bytes(path);
  ASSERT_TRUE(bytes.starts_with(expected_header));
  EXPECT_EQ(bytes.size(), expected_header.size() + 3 * (3 * 8 + 3 * 4 + 2 * 4));
  double x0;
  std::memcpy(&x0, bytes.data() + expected_header.size(), sizeof x0);  // little-endian host
  EXPECT_EQ(x0, 0.1);
}

TEST(WritePly, DoubleNormalsStayDouble) {
  // Open3D writes double nx ny nz; they had been written back as float, 7 digits of 16.
  TempDir dir;
  const auto input = dir / "open3d.ply";
  write_text(input,
             "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
             "property double z\nproperty double nx\nproperty double ny\nproperty double nz\n"
             "end_header\n0 0 0 0.1 0.2 0.9746794344808963\n1 0 0 0 0.6 0.8\n");
  const PointCloud cloud = read_point_cloud(input);
  EXPECT_TRUE(cloud.double_normals);
  write_ply(dir / "out.ply", cloud);
  EXPECT_NE(read_bytes(dir / "out.ply").find("property double nx\nproperty double ny\n"),
            std::string::npos);
  const PointCloud back = read_point_cloud(dir / "out.ply");
  EXPECT_EQ(back.normals, cloud.normals);  // bit for bit
  EXPECT_TRUE(back.double_normals);
  // One double coordinate is enough; float and integer normals stay float.
  write_text(input,
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nproperty float nx\nproperty short ny\nproperty float nz\n"
             "end_header\n0 0 0 0 1 0\n");
  EXPECT_FALSE(read_point_cloud(input).double_normals);
}

TEST(WritePly, PointsOnlyHaveNoNormalOrScalarProperties) {
  TempDir dir;
  const auto path = dir / "plain.ply";
  write_ply(path, sample_cloud(false, false));
  const std::string bytes = read_bytes(path);
  EXPECT_EQ(bytes.find("nx"), std::string::npos);
  const PointCloud back = read_point_cloud(path);
  EXPECT_FALSE(back.has_normals());
  EXPECT_TRUE(back.scalars.empty());
  EXPECT_EQ(back.positions, sample_cloud(false, false).positions);
}

TEST(WritePly, LeavesNoTemporaryFilesAndReplacesAnExistingFile) {
  TempDir dir;
  const auto path = dir / "cloud.ply";
  write_text(path, "old content");
  write_ply(path, sample_cloud(true, false));
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"cloud.ply"});
  EXPECT_EQ(read_point_cloud(path).size(), 3u);
  write_ply(path, sample_cloud(false, true));  // again, over the new file
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"cloud.ply"});
  EXPECT_FALSE(read_point_cloud(path).has_normals());
}

TEST(WritePly, MissingFolderThrowsAndLeavesNothing) {
  TempDir dir;
  const auto path = dir / "no" / "such" / "folder" / "out.ply";
  const std::string message = io_error_of([&] { write_ply(path, sample_cloud(true, true)); });
  expect_io_message(message, path, "cannot create a temporary file");
  EXPECT_FALSE(std::filesystem::exists(dir / "no"));
  EXPECT_TRUE(folder_entries(dir.path()).empty());
}

TEST(WritePly, TargetIsAFolderThrowsAndRemovesTheTemporary) {
  TempDir dir;
  const auto path = dir / "taken";
  std::filesystem::create_directory(path);
  const std::string message = io_error_of([&] { write_ply(path, sample_cloud(true, true)); });
  expect_io_message(message, path, "cannot replace the file");
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"taken"});
  EXPECT_TRUE(std::filesystem::is_empty(path));
}

void expect_refused(PointCloud cloud, const std::string& phrase) {
  TempDir dir;
  const auto path = dir / "refused.ply";
  write_text(path, "previous");
  expect_io_message(io_error_of([&] { write_ply(path, cloud); }), path, phrase);
  // Nothing written, nothing replaced.
  EXPECT_EQ(folder_entries(dir.path()), std::vector<std::string>{"refused.ply"});
  EXPECT_EQ(read_bytes(path), "previous");
}

TEST(WritePly, WithoutNormalsAScalarNxIsWrittenAsItIs) {
  // Normals written to LAS come back as the extra bytes nx, ny, nz: a cloud without normals
  // writes them as its properties, and its PLY reads back with them as normals.
  PointCloud cloud = sample_cloud(false, false);
  for (const char* name : {"nx", "ny", "nz"}) {
    cloud.scalars.push_back({name, {0.0, 0.6, 1.0}, ScalarType::float32});
  }
  TempDir dir;
  write_ply(dir / "n.ply", cloud);
  const PointCloud back = io::read_point_cloud(dir / "n.ply");
  ASSERT_TRUE(back.has_normals());
  EXPECT_EQ(back.normals[1], Eigen::Vector3d(0.6f, 0.6f, 0.6f));
}

TEST(WritePly, ValidatesBeforeWriting) {
  PointCloud normals = sample_cloud(true, false);
  normals.normals.pop_back();
  expect_refused(normals, "cannot write: 2 normals for 3 points");

  PointCloud scalars = sample_cloud(false, true);
  scalars.scalars[1].values.push_back(4);
  expect_refused(scalars, "scalar field label has 4 values for 3 points");

  PointCloud empty_name = sample_cloud(false, true);
  empty_name.scalars[0].name = "";
  expect_refused(empty_name, "cannot write: a scalar field has no name");
  PointCloud clash = sample_cloud(false, true);  // the same names once written
  clash.scalars[0].name = "a b";
  clash.scalars[1].name = "a_b";
  expect_refused(clash, "duplicate scalar field a_b");

  PointCloud reserved = sample_cloud(true, true);  // nx is the normals' name
  reserved.scalars[0].name = "nx";
  expect_refused(reserved, "scalar field name nx is reserved");
  PointCloud coordinate = sample_cloud(false, true);
  coordinate.scalars[0].name = "x";
  expect_refused(coordinate, "scalar field name x is reserved");

  PointCloud duplicate = sample_cloud(false, true);
  duplicate.scalars[1].name = "scalar_sigma";
  expect_refused(duplicate, "duplicate scalar field scalar_sigma");

  PointCloud nan = sample_cloud(false, false);
  nan.positions[1].y() = std::numeric_limits<double>::quiet_NaN();
  expect_refused(nan, "non-finite coordinate at point 1");
}

TEST(WritePly, KeepsTheInputsCommentsAfterItsOwn) {
  // CloudCompare's obj_info, a texture comment with CRLF, a comment indented: read, then written
  // back whole after "comment written by vbnoise", which an output read again does not repeat.
  TempDir dir;
  write_text(dir / "in.ply",
             "ply\nformat ascii 1.0\nobj_info Generated by CloudCompare!\ncomment TextureFile "
             "a.png\r\nelement vertex 1\n  comment\tindented\nproperty float x\nproperty float "
             "y\nproperty float z\ncomment\ncomment a\rb\x01"
             "c\nend_header\n1 2 3\n");
  const PointCloud cloud = read_point_cloud(dir / "in.ply");
  const std::vector<std::string> expected = {"obj_info Generated by CloudCompare!",
                                             "comment TextureFile a.png", "comment\tindented",
                                             "comment", "comment a b c"};
  EXPECT_EQ(cloud.comments, expected);
  write_ply(dir / "out.ply", cloud);
  const std::string head =
      "ply\nformat binary_little_endian 1.0\ncomment written by vbnoise\nobj_info Generated by "
      "CloudCompare!\ncomment TextureFile a.png\ncomment\tindented\ncomment\ncomment a b c\n"
      "element vertex 1\n";
  EXPECT_EQ(read_bytes(dir / "out.ply").substr(0, head.size()), head);
  const PointCloud again = read_point_cloud(dir / "out.ply");
  EXPECT_EQ(again.comments.front(), "comment written by vbnoise");
  write_ply(dir / "again.ply", again);
  EXPECT_EQ(read_bytes(dir / "again.ply"), read_bytes(dir / "out.ply"));
  // Lines of a caller's own making that would break the header are refused, nothing written.
  for (const std::string bad : {"comment a\nend_header", "note", "commentary", "comment a\rb"}) {
    PointCloud made = cloud;
    made.comments = {bad};
    const bool keyword = bad.starts_with("comment ");
    EXPECT_THAT(
        io_error_of([&] { write_ply(dir / "bad.ply", made); }),
        ::testing::HasSubstr(keyword ? "holds a line end" : "is no comment or obj_info line"))
        << bad;
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.ply")) << bad;
  }
}

TEST(WritePly, ANameWithBlanksIsWrittenWithUnderscores) {
  // A LAS extra-bytes name such as "Reflectance (dB)" made the PLY output fail; CloudCompare
  // writes such names with '_'.
  PointCloud cloud = sample_cloud(false, true);
  cloud.scalars[0].name = "Reflectance (dB)";
  cloud.scalars[1].name = "Gain\xc2\xb0";
  TempDir dir;
  write_ply(dir / "named.ply", cloud);
  const PointCloud back = io::read_point_cloud(dir / "named.ply");
  ASSERT_NE(back.find_scalar("Reflectance_(dB)"), nullptr);
  EXPECT_EQ(back.find_scalar("Reflectance_(dB)")->values.size(), 3u);
  EXPECT_NE(back.find_scalar("Gain__"), nullptr);
}

TEST(WritePly, RoundTripsARealisticCloud) {
  PointCloud cloud;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-1e3, 1e3);
  for (int i = 0; i < 2000; ++i)
    cloud.positions.emplace_back(uniform(rng), uniform(rng), uniform(rng));
  ScalarField sigma{"scalar_sigma", {}};
  for (const Eigen::Vector3d& p : cloud.positions) sigma.values.push_back(std::abs(p.z()));
  cloud.scalars.push_back(sigma);
  TempDir dir;
  const auto path = dir / "wavy.ply";
  write_ply(path, cloud);
  const PointCloud back = read_point_cloud(path);
  EXPECT_EQ(back.positions, cloud.positions);
  ASSERT_EQ(back.scalars.size(), 1u);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(back.scalars[0].values[i], static_cast<float>(sigma.values[i]));
  }
}

}  // namespace
}  // namespace vbnoise::test
