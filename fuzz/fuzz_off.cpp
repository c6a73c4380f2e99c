// libFuzzer harness: the OFF reader (OFF, NOFF, COFF, STOFF), as a point set and as a mesh.
#include "formats.hpp"
#include "fuzz_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  const std::filesystem::path path = "fuzz.off";
  const std::string_view bytes = fuzz::as_bytes(data, size);
  fuzz::expect_cloud_or_error(
      path, [&] { return io::detail::read_off_point_cloud(path, bytes); }, fuzz::check_cloud);
  fuzz::expect_cloud_or_error(
      path, [&] { return io::detail::read_off_mesh(path, bytes); }, fuzz::check_mesh);
  return 0;
}
