// libFuzzer harness: PCD binary_compressed bodies, i.e. liblzf's lzf_decompress and the checks
// of the declared sizes around it. The harness writes a valid header and the size prefix itself
// (a layout and a point count from the first two bytes, the compressed size from the input's
// length), so that every input reaches the decoder instead of failing on the header.
#include <array>
#include <string>

#include "formats.hpp"
#include "fuzz_checks.hpp"

namespace {

struct Layout {
  const char* fields;  // FIELDS ... DATA lines, without POINTS
  std::size_t packed;  // bytes per point in the compressed columns (`_` takes none)
};

constexpr std::array<Layout, 4> kLayouts = {{
    {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n", 12},
    {"FIELDS x y z\nSIZE 1 1 1\nTYPE U U U\nCOUNT 1 1 1\n", 3},
    {"FIELDS x y z normal_x normal_y normal_z intensity\nSIZE 4 4 4 4 4 4 2\n"
     "TYPE F F F F F F U\nCOUNT 1 1 1 1 1 1 1\n",
     26},
    {"FIELDS x _ y z fpfh\nSIZE 8 1 2 1 4\nTYPE F U I I F\nCOUNT 1 3 1 1 2\n", 19},
}};

void append_le32(std::string& out, std::uint32_t value) {
  for (int byte = 0; byte < 4; ++byte) out.push_back(static_cast<char>(value >> (8 * byte)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  if (size < 2) return 0;
  const Layout& layout = kLayouts[data[0] % kLayouts.size()];
  const std::size_t points = 1 + data[1];
  const std::string_view stream = fuzz::as_bytes(data + 2, size - 2);
  std::string file = std::string("VERSION 0.7\n") + layout.fields + "WIDTH " +
                     std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) +
                     "\nDATA binary_compressed\n";
  append_le32(file, static_cast<std::uint32_t>(stream.size()));
  append_le32(file, static_cast<std::uint32_t>(points * layout.packed));
  file.append(stream);
  const std::filesystem::path path = "fuzz.pcd";
  fuzz::expect_cloud_or_error(
      path, [&] { return io::detail::read_pcd_point_cloud(path, file); }, fuzz::check_cloud);
  return 0;
}
