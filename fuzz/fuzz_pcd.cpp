// libFuzzer harness: the PCD reader (ascii, binary and binary_compressed bodies).
#include "formats.hpp"
#include "fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  const std::filesystem::path path = "fuzz.pcd";
  fuzz::expect_cloud_or_error(
      path, [&] { return io::detail::read_pcd_point_cloud(path, fuzz::as_bytes(data, size)); },
      fuzz::check_cloud);
  return 0;
}
