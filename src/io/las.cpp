// LAS reader: versions 1.0-1.4, uncompressed point data record formats 0-10 (records may be
// longer than the format's core, as with extra bytes). Reads the public header block (signature,
// version, header size, offset to point data, format, record length, legacy and 1.4 64-bit point
// counts, scale and offset) and, per point, X Y Z (int32 * scale + offset) plus every field of the
// format as a ScalarField (intensity, return_number, number_of_returns, classification first,
// then flags, scan angle, user data, point source ID, GPS time, RGB, NIR, the wave packet
// fields; las_format.cpp) and every extra byte named by an Extra Bytes VLR, but nx, ny, nz, which
// become the normals (as the LAS writer names them). The file's header, VLRs,
// records and EVLRs are kept verbatim in PointCloud::las for the LAS writer. LAZ (compressed)
// files are refused with a clear message.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "formats.hpp"
#include "las_format.hpp"

namespace vbnoise::io::detail {
namespace las {
namespace {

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

/// A VLR whose header lies before the point data but whose payload runs past it: the offset to
/// point data or the VLR's length is wrong, so the records would be read from inside the VLRs
/// (and the VLR dropped). Fewer VLRs than declared, or a few bytes of padding after them (as LAS
/// 1.0 writers left), are read as they are.
void check_vlr_chain(const std::filesystem::path& path, std::string_view bytes,
                     const LasHeader& header) {
  const std::string_view block =
      bytes.substr(header.header_size, header.point_data_offset - header.header_size);
  const std::uint32_t count = load_le<std::uint32_t>(bytes, kVlrCountAt);
  const auto damaged = [&](std::uint32_t i, std::size_t bytes_of_vlr, std::size_t at) {
    fail(path, fmt::format("VLR {} of {} ({} bytes at byte {}) runs past the offset to point "
                           "data {}: the file is damaged",
                           i + 1, count, bytes_of_vlr, header.header_size + at,
                           header.point_data_offset));
  };
  std::size_t at = 0;
  std::uint32_t i = 0;
  for (; i < count && block.size() - at >= kVlrHeaderSize; ++i) {
    const std::size_t payload = load_le<std::uint16_t>(block, at + 20);
    if (block.size() - at - kVlrHeaderSize < payload) damaged(i, kVlrHeaderSize + payload, at);
    at += kVlrHeaderSize + payload;
  }
  // A header cut short after its record length field (22 bytes): the offset lies inside it.
  // Fewer bytes are padding (LAS 1.0's 2 bytes), whatever the count says.
  constexpr std::size_t kThroughLength = 22;
  if (i < count && block.size() - at >= kThroughLength) damaged(i, kVlrHeaderSize, at);
}

/// The first byte after the records that the header points to: the internal waveform data
/// (global encoding bit 1, LAS 1.3+) or the first EVLR (LAS 1.4, when there is one).
void read_records_limit(std::string_view bytes, LasHeader& header) {
  std::uint64_t limit = 0;
  const auto take = [&](std::uint64_t at) {
    // At the point data itself it is no offset a writer meant: not read.
    if (at > header.point_data_offset && (limit == 0 || at < limit)) limit = at;
  };
  const auto encoding = load_le<std::uint16_t>(bytes, kGlobalEncodingAt);
  if (header.version_minor >= 3 && header.header_size >= kHeaderSize13 && (encoding & 2) != 0) {
    take(load_le<std::uint64_t>(bytes, kWaveformStartAt));
  }
  if (header.version_minor >= 4 && header.header_size >= kHeaderSize14 &&
      load_le<std::uint32_t>(bytes, kEvlrCountAt) > 0) {
    take(load_le<std::uint64_t>(bytes, kFirstEvlrAt));
  }
  header.records_limit = limit;
}

}  // namespace

LasHeader parse_header(const std::filesystem::path& path, std::string_view bytes,
                       std::uint64_t file_size) {
  if (file_size < 4 || bytes.substr(0, 4) != "LASF") {
    fail(path, "not a LAS file (bad signature, expected 'LASF')");
  }
  if (file_size < kMinHeaderSize) fail(path, "truncated LAS header");
  LasHeader header;
  check_version(path, bytes, header);
  const std::size_t header_size = load_le<std::uint16_t>(bytes, kHeaderSizeAt);
  if (header_size < kMinHeaderSize || header_size > file_size) {
    fail(path, fmt::format("bad header size {} (file has {} bytes)", header_size, file_size));
  }
  header.point_data_offset = load_le<std::uint32_t>(bytes, kPointDataOffsetAt);
  if (header.point_data_offset < header_size || header.point_data_offset > file_size) {
    fail(path, fmt::format("bad offset to point data {}", header.point_data_offset));
  }
  header.header_size = header_size;
  check_vlr_chain(path, bytes, header);
  read_records_limit(bytes, header);
  read_point_format(path, bytes, header);
  read_point_count(path, bytes, header_size, header);
  read_scale_offset(path, bytes, header);
  return header;
}

void check_point_count(const std::filesystem::path& path, const LasHeader& header,
                       std::uint64_t file_size) {
  if (header.point_count == 0) fail(path, "contains no points");
  const std::uint64_t available = (file_size - header.point_data_offset) / header.record_length;
  if (header.point_count > available) {
    fail(path, fmt::format("truncated point data: header declares {} points, file holds {}",
                           header.point_count, available));
  }
  // The EVLRs' bytes were read as points, and the output's header pointed to none.
  const std::uint64_t room =
      header.records_limit == 0
          ? available
          : (header.records_limit - header.point_data_offset) / header.record_length;
  if (header.point_count > room) {
    fail(path, fmt::format("the header declares {} points, but the waveform data or EVLRs it "
                           "points to start at byte {}, after {} points",
                           header.point_count, header.records_limit, room));
  }
}

namespace {

/// The Extra Bytes descriptors of the file's LASF_Spec record 4 VLR (none when absent).
std::vector<ExtraBytesDescriptor> read_descriptors(std::string_view bytes,
                                                   const LasHeader& header) {
  const std::string_view block =
      bytes.substr(header.header_size, header.point_data_offset - header.header_size);
  for (const VlrView& vlr : walk_vlrs(block, load_le<std::uint32_t>(bytes, kVlrCountAt))) {
    if (vlr.user_id == "LASF_Spec" && vlr.record_id == kExtraBytesRecordId) {
      return parse_descriptors(block.substr(vlr.begin + kVlrHeaderSize, vlr.payload));
    }
  }
  return {};
}

}  // namespace

std::vector<FieldSpec> extra_fields(const std::vector<ExtraBytesDescriptor>& descriptors,
                                    std::size_t at, std::size_t record_length) {
  std::vector<FieldSpec> fields;
  for (const ExtraBytesDescriptor& d : descriptors) {
    const std::size_t size = extra_bytes_size(d);
    if (size == 0 || at + size > record_length) break;  // reserved type or mismatch
    if (d.data_type >= kUChar && d.data_type <= kDouble && !d.name.empty()) {
      fields.push_back({d.name, at, d.data_type, 0, 0, (d.options & 0x18) != 0, d.scale, d.offset});
    }
    at += size;
  }
  return fields;
}

std::vector<FieldSpec> record_fields(std::string_view bytes, const LasHeader& header) {
  std::vector<FieldSpec> fields = core_fields(header.point_format);
  const std::vector<FieldSpec> extras = extra_fields(
      read_descriptors(bytes, header), kMinRecordLength[header.point_format], header.record_length);
  fields.insert(fields.end(), extras.begin(), extras.end());
  return fields;
}

std::vector<FieldSpec> take_normal_fields(std::vector<FieldSpec>& fields) {
  std::vector<FieldSpec> normals;
  for (const char* name : {"nx", "ny", "nz"}) {
    const auto named = [&](const FieldSpec& f) { return f.name == name; };
    if (std::count_if(fields.begin(), fields.end(), named) != 1) return {};
    normals.push_back(*std::find_if(fields.begin(), fields.end(), named));
  }
  std::erase_if(fields, [](const FieldSpec& f) {
    return f.name == "nx" || f.name == "ny" || f.name == "nz";
  });
  return normals;
}

Eigen::Vector3d decode_position(std::string_view record, const LasHeader& header) {
  Eigen::Vector3d position;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const auto raw = load_le<std::int32_t>(record, 4 * axis);
    position[axis] = raw * header.scale[axis] + header.offset[axis];
  }
  return position;
}

std::shared_ptr<LasSource> make_source(std::string_view bytes, const LasHeader& header,
                                       std::string records, std::string_view trailer,
                                       std::uint64_t trailer_size) {
  auto source = std::make_shared<LasSource>();
  source->header = std::string(bytes.substr(0, header.header_size));
  source->vlrs =
      std::string(bytes.substr(header.header_size, header.point_data_offset - header.header_size));
  source->records = std::move(records);
  // Before 1.3 nothing may follow the points; from 1.3 on, waveforms and EVLRs do.
  if (header.version_minor >= 3) {
    source->evlrs = std::string(trailer);
    source->evlrs_size = trailer_size;
  }
  source->point_format = header.point_format;
  source->record_length = header.record_length;
  source->extra_bytes_at = kMinRecordLength[header.point_format];
  return source;
}

}  // namespace las

PointCloud read_las_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  using namespace las;
  const LasHeader header = parse_header(path, bytes, bytes.size());
  check_point_count(path, header, bytes.size());
  const auto count = static_cast<std::size_t>(header.point_count);
  std::vector<FieldSpec> specs = record_fields(bytes, header);
  const std::vector<FieldSpec> normals = take_normal_fields(specs);
  PointCloud cloud;
  cloud.positions.reserve(count);
  if (!normals.empty()) cloud.normals.reserve(count);
  for (const FieldSpec& spec : normals) {
    cloud.double_normals |= scalar_type_of(spec) == ScalarType::float64;
  }
  for (const FieldSpec& spec : specs) {
    cloud.scalars.push_back({spec.name, {}, scalar_type_of(spec)});
    cloud.scalars.back().values.reserve(count);
  }
  for (std::size_t i = 0; i < count; ++i) {
    const std::string_view record =
        bytes.substr(header.point_data_offset + i * header.record_length, header.record_length);
    cloud.positions.push_back(decode_position(record, header));
    if (!normals.empty()) {
      cloud.normals.emplace_back(decode_field(record, normals[0]), decode_field(record, normals[1]),
                                 decode_field(record, normals[2]));
    }
    for (std::size_t f = 0; f < specs.size(); ++f) {
      cloud.scalars[f].values.push_back(decode_field(record, specs[f]));
    }
  }
  check_positions(path, cloud, "point");
  const std::size_t records_end = header.point_data_offset + count * header.record_length;
  cloud.las = make_source(
      bytes, header,
      std::string(bytes.substr(header.point_data_offset, records_end - header.point_data_offset)),
      bytes.substr(records_end), bytes.size() - records_end);
  return cloud;
}

}  // namespace vbnoise::io::detail
