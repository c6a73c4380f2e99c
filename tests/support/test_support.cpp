#include "test_support.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vbnoise::test {

TempDir::TempDir() {
  std::random_device device;
  const auto base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    path_ = base / std::string("vbnoise-test-").append(std::to_string(device()));
    if (std::filesystem::create_directory(path_)) return;
  }
  throw std::runtime_error("cannot create a temporary folder");
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

namespace {

std::string shell_quote(const std::string& arg) {
  std::string quoted = "'";
  for (char c : arg) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  quoted.push_back('\'');
  return quoted;
}

}  // namespace

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string without_las_date(std::string bytes) {
  if (bytes.size() >= 94 && bytes.compare(0, 4, "LASF") == 0) bytes.replace(90, 4, 4, '\0');
  return bytes;
}

std::string read_file_undated(const std::filesystem::path& path) {
  return without_las_date(read_file(path));
}

std::string cli_path() {
  const char* configured = std::getenv("VBNOISE_CLI");
  return configured != nullptr ? configured : VBNOISE_CLI_PATH;
}

CliResult run_cli(const std::vector<std::string>& args, const std::string& shell_prefix) {
  TempDir capture;
  std::string command = shell_prefix + "exec " + shell_quote(cli_path());
  for (const std::string& arg : args) command.append(" ").append(shell_quote(arg));
  command.append(" </dev/null >").append(shell_quote((capture / "out").string()));
  command.append(" 2>").append(shell_quote((capture / "err").string()));
  const int status = std::system(command.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, read_file(capture / "out"), read_file(capture / "err")};
}

std::filesystem::path shared_data_dir() {
  const char* configured = std::getenv("VBNOISE_SHARED_DATA");
  const std::filesystem::path data = configured != nullptr ? configured : VBNOISE_SHARED_DATA_PATH;
  if (std::filesystem::is_directory(data)) return std::filesystem::weakly_canonical(data);
  return {};
}

std::vector<Eigen::Vector3d> two_walled_sphere(int per_wall, double gap, double outer_noise,
                                               double inner_noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 2 * per_wall; ++i) {
    const bool outer = i % 2 == 0;
    Eigen::Vector3d direction(gauss(rng), gauss(rng), gauss(rng));
    direction.normalize();
    const double radius =
        outer ? 1.0 + outer_noise * gauss(rng) : 1.0 - gap + inner_noise * gauss(rng);
    points.push_back(radius * direction);
  }
  return points;
}

}  // namespace vbnoise::test
