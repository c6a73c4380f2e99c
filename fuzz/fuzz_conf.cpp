// libFuzzer harness: Stanford scan sets (.conf). The input becomes scan.conf in a private
// folder that also holds two small scans, a.xyz and b.ply, for its bmesh lines to name; it is
// read through read_point_cloud, as the CLI reads it (the listed scans included).
#include <unistd.h>

#include <fstream>

#include "fuzz_checks.hpp"

namespace {

void write(const std::filesystem::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

/// Removes the private folder when the process exits.
struct RemoveAtExit {
  std::filesystem::path dir;
  ~RemoveAtExit() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
};

/// The private folder, made once per process with its two scans.
const std::filesystem::path& folder() {
  static const std::filesystem::path made = [] {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("vbnoise-fuzz-conf-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    static const RemoveAtExit cleanup{dir};
    write(dir / "a.xyz", "0 0 0\n1 0 0\n0 1 0\n1 1 0.5\n");
    write(dir / "b.ply",
          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
          "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
          "end_header\n0 0 1 0 0 1\n1 0 1 0 0 1\n0 1 1 0 0 1\n");
    return dir;
  }();
  return made;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  const std::filesystem::path path = folder() / "scan.conf";
  write(path, fuzz::as_bytes(data, size));
  fuzz::expect_cloud_or_error(
      path, [&] { return io::read_point_cloud(path); }, fuzz::check_cloud);
  return 0;
}
