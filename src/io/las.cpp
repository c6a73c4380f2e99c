// LAS reader: versions 1.0-1.4, uncompressed point data record formats 0-10 (records may be
// longer than the format's core, as with extra bytes). Reads the public header block (signature,
// version, header size, offset to point data, format, record length, legacy and 1.4 64-bit point
// counts, scale and offset) and, per point, X Y Z (int32 * scale + offset) plus the ScalarFields
// intensity, return_number, number_of_returns and classification. VLRs, EVLRs, GPS time,
// colours and waveforms are read past. LAZ (compressed) files are refused with a clear message.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

// Byte offsets in the public header block (identical in all versions up to 1.4's additions).
constexpr std::size_t kVersionMajorAt = 24;
constexpr std::size_t kVersionMinorAt = 25;
constexpr std::size_t kHeaderSizeAt = 94;
constexpr std::size_t kPointDataOffsetAt = 96;
constexpr std::size_t kPointFormatAt = 104;
constexpr std::size_t kRecordLengthAt = 105;
constexpr std::size_t kLegacyPointCountAt = 107;
constexpr std::size_t kScaleAt = 131;         // x, y, z doubles
constexpr std::size_t kOffsetAt = 155;        // x, y, z doubles
constexpr std::size_t kPointCount14At = 247;  // uint64, LAS 1.4 only
constexpr std::size_t kMinHeaderSize = 227;   // LAS 1.0-1.2
constexpr std::size_t kHeaderSize14 = 375;

// Shortest record of each point data format: 0 core, 1 + GPS time, 2 + RGB, 3 + both,
// 4/5 + wave packet, 6 new core with GPS time, 7 + RGB, 8 + NIR, 9/10 + wave packet.
constexpr std::array<std::size_t, 11> kMinRecordLength = {20, 28, 26, 34, 57, 63,
                                                          30, 36, 38, 59, 67};

template <typename T>
T load_le(std::string_view bytes, std::size_t at) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), bytes.data() + at, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  T value;
  std::memcpy(&value, raw.data(), sizeof(T));
  return value;
}

struct LasHeader {
  int version_minor = 0;
  std::size_t point_data_offset = 0;
  int point_format = 0;
  std::size_t record_length = 0;
  std::uint64_t point_count = 0;
  std::array<double, 3> scale{};
  std::array<double, 3> offset{};
};

void check_version(const std::filesystem::path& path, std::string_view bytes, LasHeader& header) {
  const int major = static_cast<unsigned char>(bytes[kVersionMajorAt]);
  const int minor = static_cast<unsigned char>(bytes[kVersionMinorAt]);
  if (major != 1 || minor > 4) {
    fail(path, fmt::format("unsupported LAS version {}.{} (1.0-1.4 are)", major, minor));
  }
  header.version_minor = minor;
}

void read_point_format(const std::filesystem::path& path, std::string_view bytes,
                       LasHeader& header) {
  const auto format_byte = load_le<std::uint8_t>(bytes, kPointFormatAt);
  // LASzip marks compressed point data by setting the top bits of the format id.
  if (format_byte & 0xC0) fail(path, "compressed LAZ is not supported (decompress it to LAS)");
  header.point_format = format_byte;
  if (header.point_format > 10) {
    fail(path, fmt::format("unsupported point data format {}", header.point_format));
  }
  header.record_length = load_le<std::uint16_t>(bytes, kRecordLengthAt);
  const std::size_t needed = kMinRecordLength[header.point_format];
  if (header.record_length < needed) {
    fail(path, fmt::format("record length {} too short for point format {} (needs {})",
                           header.record_length, header.point_format, needed));
  }
}

void read_point_count(const std::filesystem::path& path, std::string_view bytes,
                      std::size_t header_size, LasHeader& header) {
  header.point_count = load_le<std::uint32_t>(bytes, kLegacyPointCountAt);
  if (header.version_minor < 4) return;
  if (header_size < kHeaderSize14) {
    fail(path, fmt::format("LAS 1.4 header size {} is below {}", header_size, kHeaderSize14));
  }
  // Formats 6-10 leave the legacy count at 0; the 64-bit count is the authority in 1.4.
  const auto count64 = load_le<std::uint64_t>(bytes, kPointCount14At);
  if (count64 != 0) header.point_count = count64;
}

void read_scale_offset(const std::filesystem::path& path, std::string_view bytes,
                       LasHeader& header) {
  for (std::size_t axis = 0; axis < 3; ++axis) {
    header.scale[axis] = load_le<double>(bytes, kScaleAt + 8 * axis);
    header.offset[axis] = load_le<double>(bytes, kOffsetAt + 8 * axis);
    if (!std::isfinite(header.scale[axis]) || header.scale[axis] == 0.0) {
      fail(path, fmt::format("invalid {} scale factor {}", "xyz"[axis], header.scale[axis]));
    }
    if (!std::isfinite(header.offset[axis])) {
      fail(path, fmt::format("invalid {} offset {}", "xyz"[axis], header.offset[axis]));
    }
  }
}

LasHeader read_header(const std::filesystem::path& path, std::string_view bytes) {
  if (bytes.size() < 4 || bytes.substr(0, 4) != "LASF") {
    fail(path, "not a LAS file (bad signature, expected 'LASF')");
  }
  if (bytes.size() < kMinHeaderSize) fail(path, "truncated LAS header");
  LasHeader header;
  check_version(path, bytes, header);
  const std::size_t header_size = load_le<std::uint16_t>(bytes, kHeaderSizeAt);
  if (header_size < kMinHeaderSize || header_size > bytes.size()) {
    fail(path, fmt::format("bad header size {} (file has {} bytes)", header_size, bytes.size()));
  }
  header.point_data_offset = load_le<std::uint32_t>(bytes, kPointDataOffsetAt);
  if (header.point_data_offset < header_size || header.point_data_offset > bytes.size()) {
    fail(path, fmt::format("bad offset to point data {}", header.point_data_offset));
  }
  read_point_format(path, bytes, header);
  read_point_count(path, bytes, header_size, header);
  read_scale_offset(path, bytes, header);
  return header;
}

/// The scalar fields kept from each record, in this order.
struct LasFields {
  ScalarField intensity{"intensity", {}};
  ScalarField return_number{"return_number", {}};
  ScalarField number_of_returns{"number_of_returns", {}};
  ScalarField classification{"classification", {}};

  void reserve(std::size_t count) {
    for (ScalarField* field : {&intensity, &return_number, &number_of_returns, &classification}) {
      field->values.reserve(count);
    }
  }
};

/// Byte 14 onwards differ between the legacy formats (0-5) and the 1.4 ones (6-10).
void read_record_fields(std::string_view record, bool legacy, LasFields& fields) {
  fields.intensity.values.push_back(load_le<std::uint16_t>(record, 12));
  const auto returns = load_le<std::uint8_t>(record, 14);
  if (legacy) {
    fields.return_number.values.push_back(returns & 0x07);
    fields.number_of_returns.values.push_back((returns >> 3) & 0x07);
    // Bits 5-7 are the synthetic / key-point / withheld flags, not the class.
    fields.classification.values.push_back(load_le<std::uint8_t>(record, 15) & 0x1F);
  } else {
    fields.return_number.values.push_back(returns & 0x0F);
    fields.number_of_returns.values.push_back((returns >> 4) & 0x0F);
    fields.classification.values.push_back(load_le<std::uint8_t>(record, 16));
  }
}

}  // namespace

PointCloud read_las_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  const LasHeader header = read_header(path, bytes);
  if (header.point_count == 0) fail(path, "contains no points");
  const std::size_t available = (bytes.size() - header.point_data_offset) / header.record_length;
  if (header.point_count > available) {
    fail(path, fmt::format("truncated point data: header declares {} points, file holds {}",
                           header.point_count, available));
  }
  const auto count = static_cast<std::size_t>(header.point_count);
  const bool legacy = header.point_format <= 5;
  PointCloud cloud;
  cloud.positions.reserve(count);
  LasFields fields;
  fields.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::string_view record =
        bytes.substr(header.point_data_offset + i * header.record_length, header.record_length);
    Eigen::Vector3d position;
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const auto raw = load_le<std::int32_t>(record, 4 * axis);
      position[axis] = raw * header.scale[axis] + header.offset[axis];
    }
    cloud.positions.push_back(position);
    read_record_fields(record, legacy, fields);
  }
  check_positions(path, cloud, "point");
  cloud.scalars = {std::move(fields.intensity), std::move(fields.return_number),
                   std::move(fields.number_of_returns), std::move(fields.classification)};
  return cloud;
}

}  // namespace vbnoise::io::detail
