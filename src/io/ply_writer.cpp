// PLY writer: binary_little_endian only, one `vertex` element with x, y, z as double, nx, ny, nz
// as float when the cloud has normals, then every scalar field as float. The bytes go to a
// temporary file beside the target that is renamed over it, so readers never see half a file.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <system_error>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

bool is_reserved_name(const std::string& name) {
  static const std::array<std::string_view, 6> kReserved = {"x", "y", "z", "nx", "ny", "nz"};
  return std::find(kReserved.begin(), kReserved.end(), name) != kReserved.end();
}

/// A PLY property name is one header token: non-empty, printable, no blanks.
bool is_valid_name(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return byte > 0x20 && byte < 0x7f;
  });
}

void validate(const std::filesystem::path& path, const PointCloud& cloud) {
  const std::size_t count = cloud.positions.size();
  if (!cloud.normals.empty() && cloud.normals.size() != count) {
    fail(path, fmt::format("cannot write: {} normals for {} points", cloud.normals.size(), count));
  }
  for (std::size_t i = 0; i < cloud.scalars.size(); ++i) {
    const ScalarField& field = cloud.scalars[i];
    if (!is_valid_name(field.name)) {
      fail(path,
           fmt::format("cannot write: invalid scalar field name {}", quote_token(field.name)));
    }
    if (is_reserved_name(field.name)) {
      fail(path, fmt::format("cannot write: scalar field name {} is reserved", field.name));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (cloud.scalars[j].name == field.name) {
        fail(path, fmt::format("cannot write: duplicate scalar field {}", field.name));
      }
    }
    if (field.values.size() != count) {
      fail(path, fmt::format("cannot write: scalar field {} has {} values for {} points",
                             field.name, field.values.size(), count));
    }
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (!cloud.positions[i].allFinite()) {
      fail(path, fmt::format("cannot write: non-finite coordinate at point {}", i));
    }
  }
}

std::string make_header(const PointCloud& cloud) {
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by vbnoise\n";
  header += fmt::format("element vertex {}\n", cloud.size());
  header += "property double x\nproperty double y\nproperty double z\n";
  if (cloud.has_normals()) header += "property float nx\nproperty float ny\nproperty float nz\n";
  for (const ScalarField& field : cloud.scalars) header += "property float " + field.name + "\n";
  return header + "end_header\n";
}

template <typename T>
char* put_little_endian(char* out, T value) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  return std::copy(raw.begin(), raw.end(), out);
}

std::string make_body(const PointCloud& cloud) {
  const std::size_t record = 3 * sizeof(double) + (cloud.has_normals() ? 3 * sizeof(float) : 0) +
                             cloud.scalars.size() * sizeof(float);
  std::string body(record * cloud.size(), '\0');
  char* out = body.data();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) out = put_little_endian(out, cloud.positions[i][axis]);
    if (cloud.has_normals()) {
      for (int axis = 0; axis < 3; ++axis) {
        out = put_little_endian(out, static_cast<float>(cloud.normals[i][axis]));
      }
    }
    for (const ScalarField& field : cloud.scalars) {
      out = put_little_endian(out, static_cast<float>(field.values[i]));
    }
  }
  return body;
}

/// Removes the temporary file unless release() was called (after the rename).
class TempFileGuard {
 public:
  explicit TempFileGuard(std::filesystem::path path) : path_(std::move(path)) {}
  ~TempFileGuard() {
    if (active_) {
      std::error_code ignored;
      std::filesystem::remove(path_, ignored);
    }
  }
  TempFileGuard(const TempFileGuard&) = delete;
  TempFileGuard& operator=(const TempFileGuard&) = delete;
  void release() { active_ = false; }

 private:
  std::filesystem::path path_;
  bool active_ = true;
};

/// Creates a fresh ".NAME.tmp-XXXXXXXX" beside `target`; "x" (exclusive create) makes sure we
/// never write into someone else's file, and unlike mkstemp the mode follows the umask.
std::FILE* create_temp_file(const std::filesystem::path& target, std::filesystem::path& temp) {
  std::random_device entropy;
  const std::filesystem::path folder =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  for (int attempt = 0; attempt < 64; ++attempt) {
    temp = folder / fmt::format(".{}.tmp-{:08x}", target.filename().string(), entropy());
    if (std::FILE* file = std::fopen(temp.c_str(), "wbx")) return file;
    if (errno != EEXIST) break;
  }
  fail(target, fmt::format("cannot create a temporary file in {}: {}", folder.string(),
                           std::strerror(errno)));
}

void write_atomically(const std::filesystem::path& target, const std::string& header,
                      const std::string& body) {
  std::filesystem::path temp;
  std::FILE* file = create_temp_file(target, temp);
  TempFileGuard guard(temp);
  const bool written = std::fwrite(header.data(), 1, header.size(), file) == header.size() &&
                       std::fwrite(body.data(), 1, body.size(), file) == body.size() &&
                       std::fflush(file) == 0;
  const int write_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) {
    fail(target, fmt::format("write error: {}", std::strerror(written ? errno : write_errno)));
  }
  std::error_code error;
  std::filesystem::rename(temp, target, error);
  if (error) fail(target, fmt::format("cannot replace the file: {}", error.message()));
  guard.release();
}

}  // namespace

void write_ply_binary(const std::filesystem::path& path, const PointCloud& cloud) {
  if (!path.has_filename()) fail(path, "cannot write: not a file name");
  validate(path, cloud);
  write_atomically(path, make_header(cloud), make_body(cloud));
}

}  // namespace vbnoise::io::detail
