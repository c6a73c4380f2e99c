// libFuzzer harness: the LAS reader (1.0-1.4, point formats 0-10).
#include "formats.hpp"
#include "fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  const std::filesystem::path path = "fuzz.las";
  fuzz::expect_cloud_or_error(
      path, [&] { return io::detail::read_las_point_cloud(path, fuzz::as_bytes(data, size)); },
      fuzz::check_cloud);
  return 0;
}
