// End-to-end tests of `vbnoise fit`, `--help` and `--version`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/core.h>

#include "test_support.hpp"
#include "vbnoise/synthetic.hpp"

namespace vbnoise::test {
namespace {

using ::testing::HasSubstr;

TEST(CliFit, VersionAndHelpExitZero) {
  const CliResult version = run_cli({"--version"});
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_THAT(version.out, HasSubstr("vbnoise"));
  const CliResult help = run_cli({"--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.out, HasSubstr("estimate"));
  EXPECT_THAT(help.out, HasSubstr("fit"));
}

TEST(CliFit, NoSubcommandOrUnknownOptionIsAUsageError) {
  EXPECT_EQ(run_cli({}).exit_code, 2);
  EXPECT_EQ(run_cli({"fit", "--no-such-option"}).exit_code, 2);
  EXPECT_EQ(run_cli({"fit", "--demo", "--selection", "best"}).exit_code, 2);
  EXPECT_EQ(run_cli({"fit"}).exit_code, 2);  // neither FILE nor --demo
}

TEST(CliFit, DemoPrintsEveryTriedLatticeAndSelectsSix) {
  const CliResult result = run_cli({"fit", "--demo"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("selected m: 6"));
  EXPECT_THAT(result.out, HasSubstr("C_KL"));
  for (const char* row : {"\n   4 ", "\n   5 ", "\n   6 ", "\n   7 "}) {
    EXPECT_THAT(result.out, HasSubstr(row));
  }
}

TEST(CliFit, FitsATextFile) {
  TempDir dir;
  std::string text = "# x y z\n";
  for (const Eigen::Vector3d& p : wavy_surface_samples(130, 0.05, 3)) {
    text += fmt::format("{:.17g} {:.17g} {:.17g}\n", p.x(), p.y(), p.z());
  }
  write_text(dir / "surface.xyz", text);
  const CliResult result =
      run_cli({"fit", (dir / "surface.xyz").string(), "--r", "1", "--selection", "exhaustive"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_THAT(result.out, HasSubstr("status: ok"));
  EXPECT_THAT(result.out, HasSubstr("\n   8 "));  // exhaustive goes up to m = 8 for 130 points
}

TEST(CliFit, TooFewPointsIsBadInput) {
  TempDir dir;
  write_text(dir / "few.xyz", "0 0 0\n1 0 0\n0 1 0\n1 1 1\n");
  const CliResult result = run_cli({"fit", (dir / "few.xyz").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err, HasSubstr("too_few_points"));
}

TEST(CliFit, MissingFileIsBadInput) {
  const CliResult result = run_cli({"fit", "/no/such/file.xyz"});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_THAT(result.err, HasSubstr("/no/such/file.xyz"));
}

}  // namespace
}  // namespace vbnoise::test
