// Every input a fuzz harness crashed on, kept in tests/data/regressions/<harness>/, replayed
// through the reader as a file: it must now give a cloud or an IoError whose one line starts
// with the name of the file the user gave. (scripts/fuzz.sh replays them in the harnesses too.)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>

#include "test_support.hpp"
#include "vbnoise/io/point_io.hpp"

namespace vbnoise::test {
namespace {

/// The file name each reader harness gives its input.
const std::map<std::string, std::string> kHarnessFile = {
    {"fuzz_ply", "fuzz.ply"}, {"fuzz_text", "fuzz.xyz"}, {"fuzz_off", "fuzz.off"},
    {"fuzz_las", "fuzz.las"}, {"fuzz_pcd", "fuzz.pcd"},  {"fuzz_conf", "scan.conf"},
};

/// The folder fuzz_conf reads its input in: the same two scans beside it.
void add_conf_scans(const TempDir& dir) {
  write_text(dir / "a.xyz", "0 0 0\n1 0 0\n0 1 0\n1 1 0.5\n");
  write_text(dir / "b.ply",
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
             "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
             "end_header\n0 0 1 0 0 1\n1 0 1 0 0 1\n0 1 1 0 0 1\n");
}

TEST(FuzzRegressions, EveryKeptInputIsACloudOrAOneLineError) {
  const std::filesystem::path root = VBNOISE_REGRESSIONS_DIR;
  std::size_t replayed = 0;
  for (const auto& [harness, name] : kHarnessFile) {
    if (!std::filesystem::is_directory(root / harness)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(root / harness)) {
      SCOPED_TRACE(entry.path().string());
      TempDir dir;
      if (harness == "fuzz_conf") add_conf_scans(dir);
      const auto input = dir / name;
      write_text(input, read_file(entry.path()));
      try {
        EXPECT_GT(io::read_point_cloud(input).size(), 0u);
      } catch (const io::IoError& error) {
        const std::string message = error.what();
        EXPECT_TRUE(message.starts_with(input.string() + ": ")) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      }
      ++replayed;
    }
  }
  EXPECT_GT(replayed, 0u);
}

}  // namespace
}  // namespace vbnoise::test
