// libFuzzer harness: the text reader (.xyz .txt .csv .pts .pwn .asc: x y z [nx ny nz]). Each input
// is read three times: as a generic text file, as a .pts, whose count lines start scans, and with
// its first line as the caller's column names (ReadOptions::columns) for the rest.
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
  const std::string_view bytes = fuzz::as_bytes(data, size);
  const std::size_t end = bytes.find('\n');
  if (end == std::string_view::npos) return 0;
  const std::filesystem::path named = "fuzz.csv";
  fuzz::expect_cloud_or_error(
      named,
      [&] {
        return io::detail::read_text_point_cloud(named, bytes.substr(end + 1),
                                                 bytes.substr(0, end));
      },
      fuzz::check_cloud);
  return 0;
}
