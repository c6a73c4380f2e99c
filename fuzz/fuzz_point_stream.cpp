// libFuzzer harness: the streamed reader and writer (io::PointStream, write_stream_output)
// against the whole-file reader and writer, on the same file. The first byte picks .ply or
// .las. Whenever both readers accept the file they must give the same positions bit for bit,
// and the streamed output must equal the in-memory output byte for byte; any failure must be
// an IoError naming the file.
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "fuzz_checks.hpp"
#include "vbnoise/box.hpp"
#include "vbnoise/io/point_stream.hpp"

namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vbnoise;
  if (size < 1) return 0;
  const bool las = data[0] & 1;
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string stem = "vbnoise_fuzz_stream_" + std::to_string(::getpid());
  const std::filesystem::path path = dir / (stem + (las ? ".las" : ".ply"));
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  const bool streamable = io::PointStream::streamable(path);
  try {
    const io::PointStream stream(path);
    if (!streamable) fuzz::finding("streamable() is false for a file the stream opens");
    std::vector<Eigen::Vector3d> positions, normals, all;
    for (std::uint64_t begin = 0; begin < stream.size(); begin += 7) {
      const std::size_t count =
          static_cast<std::size_t>(std::min<std::uint64_t>(7, stream.size() - begin));
      stream.read(begin, count, positions, normals);
      all.insert(all.end(), positions.begin(), positions.end());
    }
    PointCloud cloud;
    try {
      cloud = io::read_point_cloud(path);
    } catch (const io::IoError& error) {
      fuzz::check_error(error, path);
      std::filesystem::remove(path);
      return 0;  // the whole-file reader is stricter about what follows the points
    }
    if (cloud.positions.size() != all.size() ||
        std::memcmp(cloud.positions.data(), all.data(), all.size() * sizeof(Eigen::Vector3d)) !=
            0) {
      fuzz::finding("the stream's positions differ from read_point_cloud's");
    }
    const std::vector<double> sigma(cloud.size(), 0.25);
    const std::filesystem::path whole = dir / (stem + "_whole" + (las ? ".las" : ".ply"));
    const std::filesystem::path streamed = dir / (stem + "_streamed" + (las ? ".las" : ".ply"));
    bool whole_ok = true, streamed_ok = true;
    try {
      io::write_point_cloud(whole, io::estimate_output(cloud, sigma, {}, whole, false));
    } catch (const io::IoError&) {
      whole_ok = false;
    }
    // As the CLI sets it: estimate_output decides from the cloud's bounds.
    io::StreamOutputOptions options;
    if (!all.empty()) {
      const Box box = bounding_box(all);
      options.double_sigma = io::sigma_needs_double(box.lo, box.hi);
    }
    try {
      io::write_stream_output(
          streamed, stream, options,
          [](std::uint64_t, std::size_t count, std::vector<double>& s, std::vector<double>& l) {
            s.assign(count, 0.25);
            l.clear();
          },
          3);
    } catch (const io::IoError&) {
      streamed_ok = false;
    }
    if (whole_ok != streamed_ok) fuzz::finding("one writer failed where the other did not");
    if (whole_ok) {
      std::string a = slurp(whole), b = slurp(streamed);
      if (las && a.size() > 94 && b.size() > 94) {
        std::memset(a.data() + 90, 0, 4);  // creation day and year: today's, per write
        std::memset(b.data() + 90, 0, 4);
      }
      if (a != b) fuzz::finding("the streamed output differs from the in-memory output");
    }
    std::filesystem::remove(whole);
    std::filesystem::remove(streamed);
  } catch (const io::IoError& error) {
    fuzz::check_error(error, path);
  }
  std::filesystem::remove(path);
  return 0;
}
