// libFuzzer harness: the text reader (.xyz .txt .csv .pts .pwn .asc: x y z [nx ny nz]). Each input
// is read twice: as a generic text file, and as a .pts, whose count lines start scans.
#include "formats.hpp"
#include "fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  for (const char* name : {"fuzz.xyz", "fuzz.pts"}) {
    const std::filesystem::path path = name;
    fuzz::expect_cloud_or_error(
        path, [&] { return io::detail::read_text_point_cloud(path, fuzz::as_bytes(data, size)); },
        fuzz::check_cloud);
  }
  return 0;
}
