// `vbnoise estimate --tile-size`: out of core for binary PLY and LAS, in memory for the other
// formats; for diff and the peers the output is the untiled one byte for byte.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/core.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/io/point_stream.hpp"
#include "vbnoise/out_of_core.hpp"

namespace vbnoise::test {
namespace {

using ::testing::HasSubstr;

std::filesystem::path generated_torus(const TempDir& dir, bool normals) {
  const auto path = dir / (normals ? "torus_n.ply" : "torus.ply");
  std::vector<std::string> args{"generate", "torus",  "-o",    path.string(), "--points",
                                "20000",    "--ramp", "0.5:2", "--seed",      "3"};
  if (normals) args.push_back("--normals");
  const CliResult result = run_cli(args);
  EXPECT_EQ(result.exit_code, 0) << result.err;
  return path;
}

/// Files left in `dir` whose name starts with `prefix`.
int count_prefixed(const std::filesystem::path& dir, const std::string& prefix) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    count += entry.path().filename().string().rfind(prefix, 0) == 0;
  }
  return count;
}

/// Empty when the files hold the same bytes (a LAS file's creation date aside), else where they
/// first differ.
std::string difference(const std::filesystem::path& a, const std::filesystem::path& b) {
  const std::string x = read_file_undated(a), y = read_file_undated(b);
  if (x == y) return {};
  std::size_t at = 0;
  while (at < x.size() && at < y.size() && x[at] == y[at]) ++at;
  return fmt::format("{} ({} bytes) and {} ({} bytes) differ from byte {}", a.string(), x.size(),
                     b.string(), y.size(), at);
}

/// `vbnoise estimate input` untiled into dir/whole.ply, then with --tile-size 0.3 into
/// dir/tiled.ply; the tiled run's result.
CliResult estimate_whole_then_tiled(const std::filesystem::path& input, const TempDir& dir) {
  const CliResult whole = run_cli({"estimate", input.string(), "-o", (dir / "whole.ply").string(),
                                   "--tile-size", "none", "--quiet"});
  EXPECT_EQ(whole.exit_code, 0) << whole.err;
  return run_cli(
      {"estimate", input.string(), "-o", (dir / "tiled.ply").string(), "--tile-size", "0.3"});
}

class TiledOutput : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(TiledOutput, OutOfCoreEqualsUntiledByteForByte) {
  const auto [method, extension] = GetParam();
  TempDir dir;
  for (bool normals : {false, true}) {
    const auto input = generated_torus(dir, normals);
    const auto whole = dir / ("whole" + extension), tiled = dir / ("tiled" + extension);
    CliResult result = run_cli({"estimate", input.string(), "-o", whole.string(), "--method",
                                method, "--tile-size", "none", "--quiet"});
    ASSERT_EQ(result.exit_code, 0) << result.err;
    result = run_cli({"estimate", input.string(), "-o", tiled.string(), "--method", method,
                      "--tile-size", "0.3", "--threads", "1"});
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_THAT(result.out, HasSubstr("(out of core)"));
    EXPECT_EQ(difference(tiled, whole), "") << method << extension << " normals " << normals;
    EXPECT_EQ(count_prefixed(dir.path(), "vbnoise-tiles-"), 0);  // the tile files are gone
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, TiledOutput,
                         ::testing::Combine(::testing::Values("diff", "plane"),
                                            ::testing::Values(".ply", ".las")),
                         [](const auto& info) {
                           return std::get<0>(info.param) + std::get<1>(info.param).substr(1);
                         });

// Tiles smaller than the first halo (8 r): a point's halo reaches (2 reach + 1)^3 keys, most of
// which hold no point of their own. Their files had been most of the bytes written (3.1 GB for
// a 0.6 MB sphere at a side of one r) and were never read; now only tiles with points get files,
// and the output is the untiled one still.
TEST(CliTiles, SmallTilesWriteFilesOnlyForTilesWithPoints) {
  TempDir dir;
  const auto input = dir / "s.ply";
  ASSERT_EQ(run_cli({"generate", "sphere", "-o", input.string(), "--points", "6000"}).exit_code, 0);
  const io::PointStream stream(input);
  EstimateOptions options;
  options.k = 30;
  TileOptions tiles;
  tiles.tile_size = 0.3;  // about 1.7 r: the first halo reaches two tiles away
  OutOfCoreOptions files;
  files.temp_dir = dir.path();
  std::size_t point_files = 0;
  bool counted = false;
  options.progress = [&](std::string_view stage, double) {
    if (stage == "tiles" && !counted) {  // every tile file is written by now
      counted = true;
      for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path())) {
        point_files += entry.path().extension() == ".points";
      }
    }
    return true;
  };
  const OutOfCoreRun run = estimate_out_of_core(stream, dir / "tiled.ply", options, tiles, files);
  ASSERT_TRUE(counted);
  EXPECT_GT(run.tiling.tiles, 20u);
  EXPECT_EQ(point_files, run.tiling.tiles);
  ASSERT_EQ(run_cli({"estimate", input.string(), "-o", (dir / "whole.ply").string(), "--k", "30",
                     "--tile-size", "none", "--quiet"})
                .exit_code,
            0);
  EXPECT_EQ(difference(dir / "tiled.ply", dir / "whole.ply"), "");
}

// Outliers make fits that reach far, whose bells diff scales down by their members' home fits:
// the out-of-core run carries those radii from its first pass over the tiles to its second.
TEST(CliTiles, OutliersOutOfCoreEqualUntiled) {
  TempDir dir;
  const auto input = dir / "torus_o.ply";
  ASSERT_EQ(run_cli({"generate", "torus", "-o", input.string(), "--points", "8000", "--sigma", "1",
                     "--outliers", "0.03", "--seed", "5"})
                .exit_code,
            0);
  const CliResult result = estimate_whole_then_tiled(input, dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("(out of core)"));
  EXPECT_EQ(difference(dir / "tiled.ply", dir / "whole.ply"), "");
}

TEST(CliTiles, LasInputOutOfCoreEqualsUntiled) {
  TempDir dir;
  const auto ply = generated_torus(dir, false);
  const auto las = dir / "torus.las";
  ASSERT_EQ(run_cli({"estimate", ply.string(), "-o", las.string(), "--quiet"}).exit_code, 0);
  const auto whole = dir / "whole.las", tiled = dir / "tiled.las";
  ASSERT_EQ(run_cli({"estimate", las.string(), "-o", whole.string(), "--tile-size", "none",
                     "--quiet", "--method", "jet2"})
                .exit_code,
            0);
  const CliResult result = run_cli(
      {"estimate", las.string(), "-o", tiled.string(), "--tile-size", "0.25", "--method", "jet2"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("(out of core)"));
  EXPECT_EQ(difference(tiled, whole), "");
}

TEST(CliTiles, DoubleNormalsStayDoubleInMemoryAndOutOfCore) {
  // Open3D's PLY stores double normals: a PLY output keeps them double, and a LAS output gives
  // them double extra bytes, the same bytes either way.
  TempDir dir;
  PointCloud cloud = io::read_point_cloud(generated_torus(dir, true));
  for (Eigen::Vector3d& n : cloud.normals) n = (n + Eigen::Vector3d(1e-9, 0, 0)).normalized();
  cloud.double_normals = true;
  const auto input = dir / "double_normals.ply";
  io::write_point_cloud(input, cloud);
  for (const std::string extension : {".ply", ".las"}) {
    const auto whole = dir / ("whole" + extension), tiled = dir / ("tiled" + extension);
    ASSERT_EQ(run_cli({"estimate", input.string(), "-o", whole.string(), "--tile-size", "none",
                       "--quiet", "--method", "plane"})
                  .exit_code,
              0);
    const CliResult result = run_cli({"estimate", input.string(), "-o", tiled.string(),
                                      "--tile-size", "0.3", "--method", "plane"});
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_THAT(result.out, HasSubstr("(out of core)"));
    EXPECT_EQ(difference(tiled, whole), "") << extension;
    const PointCloud back = io::read_point_cloud(whole);
    EXPECT_TRUE(back.double_normals) << extension;
    EXPECT_EQ(back.normals, cloud.normals) << extension;  // bit for bit
  }
}

TEST(CliTiles, OutOfCoreSummaryIsTheInMemoryOnes) {
  // The out-of-core summary comes from passes over the tile files, with exact sums and exact
  // medians, not from sigma held in memory: its per-point figures are the in-memory run's.
  TempDir dir;
  PointCloud cloud = io::read_point_cloud(generated_torus(dir, false));
  ScalarField source{"point_source_id", {}, ScalarType::uint16};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    source.values.push_back(i % 5 == 0 ? 7 : (cloud.positions[i].x() < 0 ? 1 : 2));
  }
  cloud.scalars = {source};
  const auto las = dir / "lines.las";
  io::write_las(las, cloud);
  for (const char* tiles : {"none", "0.25"}) {
    const CliResult result =
        run_cli({"estimate", las.string(), "-o", (dir / fmt::format("{}.las", tiles)).string(),
                 "--tile-size", tiles, "--json", (dir / fmt::format("{}.json", tiles)).string()});
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_EQ(result.out.find("(out of core)") != std::string::npos, tiles[0] != 'n');
  }
  const auto whole = nlohmann::json::parse(read_file(dir / "none.json"));
  const auto tiled = nlohmann::json::parse(read_file(dir / "0.25.json"));
  ASSERT_EQ(tiled["sigma_by_point_source"].size(), 3u);
  EXPECT_EQ(tiled["sigma_by_point_source"], whole["sigma_by_point_source"]);
  EXPECT_EQ(tiled["sigma_over_d"]["points"], whole["sigma_over_d"]["points"]);
  EXPECT_EQ(tiled["points_without_estimate"], whole["points_without_estimate"]);
  EXPECT_GT(tiled["fits"].get<int>(), 0);
  EXPECT_EQ(tiled["fit_status"]["ok"], tiled["fits"]);
}

TEST(CliTiles, ClassesTileTheSelectedPoints) {
  // --classes had run the selected points untiled whatever --tile-size said (JSON "tiles":
  // null), so a large LAS never tiled and vb ignored the tile size. Tiled in memory now, with
  // diff's result the untiled one.
  TempDir dir;
  PointCloud cloud = io::read_point_cloud(generated_torus(dir, false));
  ScalarField classes{"classification", {}, ScalarType::uint8};
  for (std::size_t i = 0; i < cloud.size(); ++i) classes.values.push_back(i % 4 == 0 ? 6 : 2);
  cloud.scalars = {classes};
  const auto las = dir / "classes.las";
  io::write_las(las, cloud);
  for (const char* tiles : {"none", "0.3"}) {
    const CliResult result = run_cli(
        {"estimate", las.string(), "-o", (dir / fmt::format("{}.las", tiles)).string(), "--classes",
         "2", "--tile-size", tiles, "--json", (dir / fmt::format("{}.json", tiles)).string()});
    ASSERT_EQ(result.exit_code, 0) << result.err;
    EXPECT_EQ(result.out.find("(in memory)") != std::string::npos, tiles[0] != 'n') << result.out;
  }
  const auto tiled = nlohmann::json::parse(read_file(dir / "0.3.json"));
  ASSERT_TRUE(tiled["tiles"].is_object()) << tiled["tiles"];
  EXPECT_GT(tiled["tiles"]["count"].get<int>(), 1);
  EXPECT_TRUE(nlohmann::json::parse(read_file(dir / "none.json"))["tiles"].is_null());
  EXPECT_EQ(difference(dir / "0.3.las", dir / "none.las"), "");
}

TEST(CliTiles, TextInputIsTiledInMemoryWithTheSameResult) {
  TempDir dir;
  const auto ply = generated_torus(dir, false);
  const PointCloud cloud = io::read_point_cloud(ply);
  const auto xyz = dir / "torus.xyz";
  std::ofstream text(xyz);
  for (const Eigen::Vector3d& p : cloud.positions) {
    text << fmt::format("{:.17g} {:.17g} {:.17g}\n", p.x(), p.y(), p.z());
  }
  text.close();
  const CliResult result = estimate_whole_then_tiled(xyz, dir);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, ::testing::Not(HasSubstr("(out of core)")));
  // The summary says how it was tiled, and the tiles' time is not lost (it read fits 0.000).
  EXPECT_THAT(result.out, ::testing::ContainsRegex("tiles: +[0-9]+ of [0-9.e+-]+ \\(in memory\\)"));
  EXPECT_THAT(result.out, ::testing::Not(HasSubstr("fits 0.000")));
  EXPECT_EQ(difference(dir / "tiled.ply", dir / "whole.ply"), "");
}

TEST(CliTiles, VbRunsPerTile) {
  TempDir dir;
  const auto input = generated_torus(dir, false);
  const auto tiled = dir / "vb.ply";
  const CliResult result = run_cli({"estimate", input.string(), "-o", tiled.string(), "--method",
                                    "vb", "--tile-size", "0.5", "--quiet"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const PointCloud out = io::read_point_cloud(tiled);
  ASSERT_NE(out.find_scalar("scalar_lattice"), nullptr);
  std::size_t finite = 0;
  for (double sigma : out.find_scalar("scalar_sigma")->values) finite += std::isfinite(sigma);
  EXPECT_GT(finite, out.size() - 20);
}

TEST(CliTiles, BadTileOptionsAreClearErrors) {
  TempDir dir;
  const auto input = generated_torus(dir, false);
  const auto output = dir / "out.ply";
  CliResult result =
      run_cli({"estimate", input.string(), "-o", output.string(), "--tile-size", "-1"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_THAT(result.err, HasSubstr("--tile-size takes a positive length"));
  result = run_cli({"estimate", input.string(), "-o", output.string(), "--tile-size", "0.3",
                    "--temp-dir", (dir / "missing").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err, HasSubstr("missing"));
  EXPECT_FALSE(std::filesystem::exists(output));
}

}  // namespace
}  // namespace vbnoise::test
