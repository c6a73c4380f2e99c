// Helpers shared by the tests: generated surfaces, temporary folders, running the CLI.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace vbnoise::test {

/// A fresh empty folder under the system temp folder, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// The bytes of `path` (empty when it cannot be read).
std::string read_file(const std::filesystem::path& path);

/// `bytes` with a LAS file's creation day and year (header bytes 90-93) zeroed, other bytes as
/// they are: two runs either side of midnight (UTC) write the same points under two dates.
std::string without_las_date(std::string bytes);

/// without_las_date(read_file(path)): for comparing two runs' outputs byte for byte.
std::string read_file_undated(const std::filesystem::path& path);

/// Writes `text` to `path` verbatim.
void write_text(const std::filesystem::path& path, const std::string& text);

/// Result of running the vbnoise CLI.
struct CliResult {
  int exit_code;
  std::string out;  // stdout
  std::string err;  // stderr
};

/// Runs the vbnoise executable (from $VBNOISE_CLI) with `args` (shell-quoted here). A non-empty
/// `shell_prefix` runs first in the same /bin/sh, e.g. "ulimit -f 16; ".
CliResult run_cli(const std::vector<std::string>& args, const std::string& shell_prefix = "");

/// The vbnoise executable: $VBNOISE_CLI, else the one built with the tests.
std::string cli_path();

/// ../shared/data, or empty when absent (tests then GTEST_SKIP with a message).
std::filesystem::path shared_data_dir();

/// A thin shell: two concentric spheres of radii 1 and 1 - gap, `per_wall` points each, uniform
/// over them and interleaved (outer wall at even indices), each with Gaussian noise along its
/// normal (outer_noise and inner_noise, input units).
std::vector<Eigen::Vector3d> two_walled_sphere(int per_wall, double gap, double outer_noise,
                                               double inner_noise, std::uint64_t seed);

}  // namespace vbnoise::test
