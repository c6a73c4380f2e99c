// What every reader harness checks: a reader either returns a cloud that keeps the documented
// promises or throws IoError with a one-line message naming the file. Anything else (another
// exception, a broken promise, a sanitizer report) is a finding: libFuzzer stops and keeps the
// input.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>

#include "ply_format.hpp"
#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_cloud.hpp"

namespace vbnoise::fuzz {

/// Stops the run with a message: libFuzzer reports the abort as a crash and saves the input.
[[noreturn]] inline void finding(const char* what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

inline std::string_view as_bytes(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Every position finite; normals absent or one per point; every scalar one value per point.
inline void check_cloud(const PointCloud& cloud) {
  if (cloud.positions.empty()) finding("a reader returned an empty cloud");
  for (const Eigen::Vector3d& p : cloud.positions) {
    if (!p.allFinite()) finding("a reader returned a non-finite position");
  }
  if (!cloud.normals.empty() && cloud.normals.size() != cloud.size()) {
    finding("normals and positions differ in size");
  }
  for (const ScalarField& scalar : cloud.scalars) {
    if (scalar.values.size() != cloud.size()) finding("a scalar field has the wrong size");
  }
  // What a reader keeps of a PLY header, write_ply must take: an output never fails on it.
  try {
    io::detail::check_ply_comments("fuzz.ply", cloud.comments);
  } catch (const io::IoError&) {
    finding("a comment line read is refused by the PLY writer");
  }
}

/// Triangle corners index existing vertices.
inline void check_mesh(const TriangleMesh& mesh) {
  check_cloud(mesh.vertices);
  for (const auto& triangle : mesh.triangles) {
    for (int corner : triangle) {
      if (corner < 0 || static_cast<std::size_t>(corner) >= mesh.vertices.size()) {
        finding("a triangle corner is out of range");
      }
    }
  }
}

/// The promised shape of an error: "<path>: <message>" on one line.
inline void check_error(const io::IoError& error, const std::filesystem::path& path) {
  const std::string_view message = error.what();
  if (!message.starts_with(path.string() + ": ")) finding("an error does not name the file");
  if (message.find('\n') != std::string_view::npos) finding("an error spans several lines");
}

/// Runs `read` and checks its result with `check`; IoError is the documented failure.
template <typename Read, typename Check>
void expect_cloud_or_error(const std::filesystem::path& path, Read read, Check check) {
  try {
    check(read());
  } catch (const io::IoError& error) {
    check_error(error, path);
  }
}

}  // namespace vbnoise::fuzz
