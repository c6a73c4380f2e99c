#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/core.h>

#include <cmath>

#include "io_test_util.hpp"
#include "test_support.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/io/scan_configuration.hpp"
#include "vbnoise/point_index.hpp"

namespace vbnoise::io {
namespace {

using test::TempDir;
using test::write_text;
using ::testing::HasSubstr;

TEST(ScanConfiguration, PlacesPointsByTheConjugateRotation) {
  TempDir dir;
  write_text(dir / "a.xyz", "1 0 0\n0 1 0\n");
  write_text(dir / "b.xyz", "1 0 0\n");
  // b: a quarter turn about z (q = (0, 0, sin 45, cos 45)), then a shift by (10, 0, 0).
  const double h = std::sqrt(0.5);
  write_text(dir / "scans.conf", fmt::format("camera 0 0 0 0 0 0 1\n# comment\n"
                                             "bmesh a.xyz 0 0 0 0 0 0 1\n"
                                             "bmesh b.xyz 10 0 0 0 0 {} {}\n",
                                             h, h));
  const PointCloud merged = read_scan_configuration(dir / "scans.conf");
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_LT((merged.positions[0] - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  // R(q) turns x to y; R(q)^T turns x to -y.
  EXPECT_LT((merged.positions[2] - Eigen::Vector3d(10, -1, 0)).norm(), 1e-12);
  const ScalarField* scan = merged.find_scalar("scalar_scan");
  ASSERT_NE(scan, nullptr);
  EXPECT_EQ(scan->values, (std::vector<double>{0, 0, 1}));
}

TEST(ScanConfiguration, NormalsHeldAsDoublesStayDouble) {
  // Scans with double normals (decimals here) give a scan set whose writers keep them double;
  // PLY scans of float normals a float one. The merge had dropped the mark.
  TempDir dir;
  write_text(dir / "a.xyzn", "0 0 0 0 0 1\n1 0 0 0 0.6 0.8\n");
  write_text(dir / "b.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
             "end_header\n1 2 3 0 1 0\n");
  write_text(dir / "double.conf", "bmesh a.xyzn 0 0 0 0 0 0 1\nbmesh a.xyzn 1 0 0 0 0 0 1\n");
  write_text(dir / "float.conf", "bmesh b.ply 0 0 0 0 0 0 1\n");
  EXPECT_TRUE(read_point_cloud(dir / "double.conf").double_normals);
  EXPECT_FALSE(read_point_cloud(dir / "float.conf").double_normals);
}

TEST(ScanConfiguration, ColumnNamesAreGivenToEveryScan) {
  // Two headerless "y x z intensity" scans: read by their names, the intensity not merged.
  TempDir dir;
  write_text(dir / "a.txt", "1 0 0 7\n0 1 0 7\n");
  write_text(dir / "b.txt", "2 0 0 7\n");
  write_text(dir / "scans.conf", "bmesh a.txt 0 0 0 0 0 0 1\nbmesh b.txt 0 0 5 0 0 0 1\n");
  EXPECT_THAT(test::io_error_of([&] { read_point_cloud(dir / "scans.conf"); }),
              HasSubstr("scans.conf: scan "));
  const PointCloud merged = read_point_cloud(dir / "scans.conf", ReadOptions{"y x z intensity"});
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged.positions[0], Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(merged.positions[2], Eigen::Vector3d(0, 2, 5));
  EXPECT_EQ(merged.find_scalar("intensity"), nullptr);
  // A PLY scan names its own fields: the scan says so.
  write_text(dir / "c.ply",
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n");
  write_text(dir / "mixed.conf", "bmesh a.txt 0 0 0 0 0 0 1\nbmesh c.ply 0 0 0 0 0 0 1\n");
  EXPECT_THAT(
      test::io_error_of([&] { read_point_cloud(dir / "mixed.conf", ReadOptions{"x y z i"}); }),
      HasSubstr("mixed.conf: scan " + (dir / "c.ply").string() + ": column names"));
}

TEST(ScanConfiguration, MalformedLinesNameTheFileAndLine) {
  TempDir dir;
  write_text(dir / "bad.conf", "bmesh a.ply 0 0 0 0 0 1\n");
  try {
    read_scan_configuration(dir / "bad.conf");
    FAIL() << "expected IoError";
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("bad.conf"));
    EXPECT_THAT(error.what(), HasSubstr("line 1"));
  }
  write_text(dir / "empty.conf", "camera 0 0 0 0 0 0 1\n");
  EXPECT_THROW(read_scan_configuration(dir / "empty.conf"), IoError);
  write_text(dir / "missing.conf", "bmesh nothing.ply 0 0 0 0 0 0 1\n");
  EXPECT_THROW(read_scan_configuration(dir / "missing.conf"), IoError);
  write_text(dir / "self.conf", "bmesh self.conf 0 0 0 0 0 0 1\n");
  EXPECT_THROW(read_point_cloud(dir / "self.conf"), IoError);  // no endless recursion
}

/// The message of reading `text` as a .conf, or "" when it reads.
std::string conf_error(const TempDir& dir, const std::string& text) {
  write_text(dir / "a.xyz", "1 0 0\n0 1 0\n");
  write_text(dir / "t.conf", text);
  try {
    read_scan_placements(dir / "t.conf");
  } catch (const IoError& error) {
    return error.what();
  }
  return "";
}

TEST(ScanConfiguration, KeywordsAreWordsAndCommentsEndAnyLine) {
  TempDir dir;
  // "bmeshX" and "camerafoo" had passed as bmesh and camera lines.
  EXPECT_THAT(conf_error(dir, "bmeshX a.xyz 0 0 0 0 0 0 1\n"),
              HasSubstr("line 1: unknown keyword 'bmeshX'"));
  EXPECT_THAT(conf_error(dir, "camerafoo\nbmesh a.xyz 0 0 0 0 0 0 1\n"),
              HasSubstr("line 1: unknown keyword 'camerafoo'"));
  // A comment after a bmesh line had made it "expected 'bmesh FILE ...'"; a byte order mark
  // first had made the keyword unknown.
  EXPECT_EQ(conf_error(dir, "\xEF\xBB\xBF bmesh a.xyz 0 0 0 0 0 0 1  # the first scan\r\n"), "");
  write_text(dir / "a#1.xyz", "1 0 0\n0 1 0\n");  // a comment starts a word
  EXPECT_EQ(conf_error(dir, "bmesh a#1.xyz 0 0 0 0 0 0 1 #note\n"), "");
  EXPECT_THAT(conf_error(dir, "bmesh my scan.xyz 0 0 0 0 0 0 1\n"),
              HasSubstr("found 9 values after bmesh (a file name cannot hold a blank here)"));
  EXPECT_THAT(conf_error(dir, "bmesh a.xyz 0 0 0 0 0 nan 1\n"), HasSubstr("bad number 'nan'"));
  EXPECT_THAT(conf_error(dir, "bmesh a.xyz 0 0 0 0 0 0 0\n"), HasSubstr("zero quaternion"));
}

TEST(ScanConfiguration, QuaternionsOfAnyScaleAreNormalised) {
  // A quarter turn about z, at scales whose norm overflowed (the identity was used) or
  // underflowed (refused as a zero quaternion).
  TempDir dir;
  for (const char* part : {"1e200", "3e-170", "0.5"}) {
    write_text(dir / "q.conf", fmt::format("bmesh a.xyz 0 0 0 0 0 {0} {0}\n", part));
    write_text(dir / "a.xyz", "1 0 0\n");
    const std::vector<ScanPlacement> placements = read_scan_placements(dir / "q.conf");
    ASSERT_EQ(placements.size(), 1u);
    const Eigen::Vector3d p = place_point(placements[0], Eigen::Vector3d(1, 0, 0));
    EXPECT_LT((p - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12) << part;
  }
}

/// Fraction of scan `s`'s points within `radius` of a point of another scan.
double overlap_fraction(const std::vector<std::vector<Eigen::Vector3d>>& scans, std::size_t s,
                        double radius) {
  std::vector<Eigen::Vector3d> others;
  for (std::size_t t = 0; t < scans.size(); ++t) {
    if (t != s) others.insert(others.end(), scans[t].begin(), scans[t].end());
  }
  const PointIndex index(others);
  std::vector<std::uint32_t> nearest;
  std::vector<double> squared;
  std::size_t close = 0;
  for (std::size_t i = 0; i < scans[s].size(); i += 7) {  // a sample is enough
    index.k_nearest(scans[s][i], 1, nearest, squared);
    close += std::sqrt(squared[0]) <= radius;
  }
  return double(close) / ((scans[s].size() + 6) / 7);
}

TEST(ScanConfiguration, StanfordBunnyScansOverlapAfterMerging) {
  const auto data = test::shared_data_dir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent: skipping the bunny merge";
  const auto conf = data / "stanford-bunny-scans/bun.conf";
  const auto placements = read_scan_placements(conf);
  ASSERT_EQ(placements.size(), 10u);
  std::vector<std::vector<Eigen::Vector3d>> placed, plain;
  for (const ScanPlacement& placement : placements) {
    const PointCloud scan = read_point_cloud(placement.file);
    placed.emplace_back();
    plain.emplace_back();
    for (const Eigen::Vector3d& p : scan.positions) {
      placed.back().push_back(place_point(placement, p));
      plain.back().push_back(placement.rotation * p + placement.translation);
    }
  }
  // The in-scan spacing of the Cyberware scans is about 0.5 mm (0.0005 in file units).
  const PointIndex first(placed[0]);
  const double in_scan = mean_nearest_neighbour_distance(first);
  ASSERT_GT(in_scan, 1e-4);
  ASSERT_LT(in_scan, 2e-3);
  int overlapping = 0;
  for (std::size_t s = 0; s < placed.size(); ++s) {
    overlapping += overlap_fraction(placed, s, 2.0 * in_scan) >= 0.9;
  }
  EXPECT_GE(overlapping, 9) << "9 of 10 scans lie within twice the spacing of another scan";
  EXPECT_LT(overlap_fraction(plain, 1, 2.0 * in_scan), 0.2) << "R(q) p + t must not overlap";

  const PointCloud merged = read_scan_configuration(conf);
  EXPECT_EQ(merged.size(), 362272u);
}

}  // namespace
}  // namespace vbnoise::io
