// PLY writer: binary_little_endian only, one `vertex` element with x, y, z as double, nx, ny, nz
// when the cloud has normals (float, or double when the file read stored them so), then every
// scalar field in its ScalarType (float unless a reader said otherwise: a PLY's uchar colours stay
// uchar). The bytes go to a temporary file beside the target that is renamed over it, so readers
// never see half a file.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <system_error>
#include <unordered_set>

#include "ply_format.hpp"

namespace vbnoise::io::detail {
namespace {

/// x, y, z always; nx, ny, nz when the normals are written under those names. Without normals
/// a scalar nx is written as it is (a LAS file's extra bytes nx, ny, nz: normals written to LAS).
bool is_reserved_name(const std::string& name, bool normals) {
  static const std::array<std::string_view, 6> kReserved = {"x", "y", "z", "nx", "ny", "nz"};
  const auto end = normals ? kReserved.end() : kReserved.begin() + 3;
  return std::find(kReserved.begin(), end, name) != end;
}

/// A PLY property name is one header token: printable ASCII, no blanks. A LAS extra-bytes name
/// such as "Reflectance (dB)" is written "Reflectance_(dB)", as CloudCompare writes it.
std::string ply_property_name(const std::string& name) {
  std::string token = name;
  for (char& c : token) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte <= 0x20 || byte >= 0x7f) c = '_';
  }
  return token;
}

std::size_t type_size(ScalarType type) {
  constexpr std::array<std::size_t, 8> kSizes = {1, 1, 2, 2, 4, 4, 4, 8};
  return kSizes[static_cast<std::size_t>(type)];
}

template <typename T>
char* put_little_endian(char* out, T value) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  return std::copy(raw.begin(), raw.end(), out);
}

/// An integer type's value, rounded and clamped to its range (NaN: 0).
template <typename T>
char* put_integer(char* out, double value) {
  const double v = std::isnan(value) ? 0.0 : std::round(value);
  const double lo = static_cast<double>(std::numeric_limits<T>::lowest());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  return put_little_endian(out, static_cast<T>(std::clamp(v, lo, hi)));
}

char* put_scalar(char* out, ScalarType type, double value) {
  switch (type) {
    case ScalarType::int8:
      return put_integer<std::int8_t>(out, value);
    case ScalarType::uint8:
      return put_integer<std::uint8_t>(out, value);
    case ScalarType::int16:
      return put_integer<std::int16_t>(out, value);
    case ScalarType::uint16:
      return put_integer<std::uint16_t>(out, value);
    case ScalarType::int32:
      return put_integer<std::int32_t>(out, value);
    case ScalarType::uint32:
      return put_integer<std::uint32_t>(out, value);
    case ScalarType::float32:
      return put_little_endian(out, static_cast<float>(value));
    case ScalarType::float64:
      return put_little_endian(out, value);
  }
  return out;
}

/// The record of write_ply for `cloud`.
PlyRecordLayout record_layout(const PointCloud& cloud) {
  PlyRecordLayout layout;
  layout.normals = cloud.has_normals();
  layout.double_normals = cloud.double_normals;
  for (const ScalarField& field : cloud.scalars) layout.scalars.push_back({field.name, field.type});
  layout.comments = cloud.comments;
  return layout;
}

void validate(const std::filesystem::path& path, const PointCloud& cloud,
              const PlyRecordLayout& layout) {
  const std::size_t count = cloud.positions.size();
  if (!cloud.normals.empty() && cloud.normals.size() != count) {
    fail(path, fmt::format("cannot write: {} normals for {} points", cloud.normals.size(), count));
  }
  check_ply_comments(path, layout.comments);
  check_ply_scalar_names(path, layout.scalars, layout.normals);
  for (std::size_t i = 0; i < cloud.scalars.size(); ++i) {
    const ScalarField& field = cloud.scalars[i];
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

std::string make_body(const PointCloud& cloud, const PlyRecordLayout& layout) {
  std::string body(ply_record_size(layout) * cloud.size(), '\0');
  char* out = body.data();
  std::vector<double> values(cloud.scalars.size());
  const Eigen::Vector3d no_normal = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (std::size_t f = 0; f < cloud.scalars.size(); ++f) values[f] = cloud.scalars[f].values[i];
    out = encode_ply_record(out, layout, cloud.positions[i],
                            cloud.has_normals() ? cloud.normals[i] : no_normal, values.data());
  }
  return body;
}

}  // namespace

void check_ply_comments(const std::filesystem::path& path,
                        const std::vector<std::string>& comments) {
  for (const std::string& line : comments) {
    const bool keyword = [&] {
      for (const std::string_view word : {"comment", "obj_info"}) {
        if (line.starts_with(word) && (line.size() == word.size() || is_blank(line[word.size()])))
          return true;
      }
      return false;
    }();
    if (!keyword) {
      fail(path, fmt::format("cannot write: the header line {} is no comment or obj_info line",
                             quote_token(line)));
    }
    if (line.find_first_of("\n\r") != std::string::npos) {
      fail(path,
           fmt::format("cannot write: the comment line {} holds a line end", quote_token(line)));
    }
  }
}

void check_ply_scalar_names(const std::filesystem::path& path,
                            const std::vector<FieldInfo>& scalars, bool normals) {
  // A set, not a scan of the earlier names: 50,000 properties had taken 40 s.
  std::unordered_set<std::string> seen;
  for (const FieldInfo& scalar : scalars) {
    std::string name = ply_property_name(scalar.name);
    if (name.empty()) fail(path, "cannot write: a scalar field has no name");
    if (is_reserved_name(name, normals)) {
      fail(path, fmt::format("cannot write: scalar field name {} is reserved", name));
    }
    if (!seen.insert(name).second) {
      fail(path, fmt::format("cannot write: duplicate scalar field {}", name));
    }
  }
}

std::string ply_header(const PlyRecordLayout& layout, std::uint64_t count) {
  constexpr std::string_view kOurs = "comment written by vbnoise";
  std::string header = fmt::format("ply\nformat binary_little_endian 1.0\n{}\n", kOurs);
  for (const std::string& line : layout.comments) {
    if (line != kOurs) header += line + '\n';  // an output estimated again says it once
  }
  header += fmt::format("element vertex {}\n", count);
  header += "property double x\nproperty double y\nproperty double z\n";
  if (layout.normals) {
    const char* type = layout.double_normals ? "double" : "float";
    header += fmt::format("property {0} nx\nproperty {0} ny\nproperty {0} nz\n", type);
  }
  for (const FieldInfo& field : layout.scalars) {
    header +=
        fmt::format("property {} {}\n", ply_type_name(field.type), ply_property_name(field.name));
  }
  return header + "end_header\n";
}

std::size_t ply_record_size(const PlyRecordLayout& layout) {
  const std::size_t normal = layout.double_normals ? sizeof(double) : sizeof(float);
  std::size_t record = 3 * sizeof(double) + (layout.normals ? 3 * normal : 0);
  for (const FieldInfo& field : layout.scalars) record += type_size(field.type);
  return record;
}

char* encode_ply_record(char* out, const PlyRecordLayout& layout, const Eigen::Vector3d& position,
                        const Eigen::Vector3d& normal, const double* scalars) {
  for (int axis = 0; axis < 3; ++axis) out = put_little_endian(out, position[axis]);
  if (layout.normals) {
    for (int axis = 0; axis < 3; ++axis) {
      out = layout.double_normals ? put_little_endian(out, normal[axis])
                                  : put_little_endian(out, static_cast<float>(normal[axis]));
    }
  }
  for (std::size_t f = 0; f < layout.scalars.size(); ++f) {
    out = put_scalar(out, layout.scalars[f].type, scalars[f]);
  }
  return out;
}

void write_ply_binary(const std::filesystem::path& path, const PointCloud& cloud) {
  if (!path.has_filename()) fail(path, "cannot write: not a file name");
  // As the LAS writer: every reader here refuses a file of no points.
  if (cloud.positions.empty()) fail(path, "cannot write: no points");
  const PlyRecordLayout layout = record_layout(cloud);
  validate(path, cloud, layout);
  write_file_atomically(path, {ply_header(layout, cloud.size()), make_body(cloud, layout)});
}

}  // namespace vbnoise::io::detail
