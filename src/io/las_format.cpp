// The LAS layout shared by the reader and the writer: point fields per format, VLRs and the
// Extra Bytes descriptors (ASPRS LAS 1.4 R15, sections 2.6 and 4).
#include "las_format.hpp"

namespace vbnoise::io::detail::las {

namespace {

/// Fields common to the legacy formats 0-5 (R15 Table 7).
std::vector<FieldSpec> legacy_core() {
  return {
      {"intensity", 12, kUShort},
      {"return_number", 14, kUChar, 0, 0x07},
      {"number_of_returns", 14, kUChar, 3, 0x07},
      // Bits 5-7 of byte 15 are the synthetic / key-point / withheld flags, not the class.
      {"classification", 15, kUChar, 0, 0x1F},
      {"scan_direction_flag", 14, kUChar, 6, 0x01},
      {"edge_of_flight_line", 14, kUChar, 7, 0x01},
      {"synthetic", 15, kUChar, 5, 0x01},
      {"key_point", 15, kUChar, 6, 0x01},
      {"withheld", 15, kUChar, 7, 0x01},
      {"scan_angle_rank", 16, kChar},  // degrees
      {"user_data", 17, kUChar},
      {"point_source_id", 18, kUShort},
  };
}

/// Fields common to the 1.4 formats 6-10 (R15 Table 13).
std::vector<FieldSpec> core_14() {
  return {
      {"intensity", 12, kUShort},
      {"return_number", 14, kUChar, 0, 0x0F},
      {"number_of_returns", 14, kUChar, 4, 0x0F},
      {"classification", 16, kUChar},
      {"synthetic", 15, kUChar, 0, 0x01},
      {"key_point", 15, kUChar, 1, 0x01},
      {"withheld", 15, kUChar, 2, 0x01},
      {"overlap", 15, kUChar, 3, 0x01},
      {"scanner_channel", 15, kUChar, 4, 0x03},
      {"scan_direction_flag", 15, kUChar, 6, 0x01},
      {"edge_of_flight_line", 15, kUChar, 7, 0x01},
      {"user_data", 17, kUChar},
      {"scan_angle", 18, kShort},  // units of 0.006 degrees
      {"point_source_id", 20, kUShort},
      {"gps_time", 22, kDouble},
  };
}

void add_rgb(std::vector<FieldSpec>& fields, std::size_t at) {
  fields.push_back({"red", at, kUShort});
  fields.push_back({"green", at + 2, kUShort});
  fields.push_back({"blue", at + 4, kUShort});
}

/// The wave packet fields of formats 4, 5, 9 and 10 (R15 Table 12): per point, where its
/// waveform lies (the descriptor, the offset into the waveform data, the size) and where on it
/// the return is. Read as attributes like any other; a LAS output keeps them in the raw records.
void add_wave_packet(std::vector<FieldSpec>& fields, std::size_t at) {
  fields.push_back({"wave_packet_index", at, kUChar});
  fields.push_back({"waveform_data_offset", at + 1, kULongLong});         // bytes
  fields.push_back({"waveform_packet_size", at + 9, kULong});             // bytes
  fields.push_back({"return_point_waveform_location", at + 13, kFloat});  // picoseconds
  fields.push_back({"waveform_xt", at + 17, kFloat});
  fields.push_back({"waveform_yt", at + 21, kFloat});
  fields.push_back({"waveform_zt", at + 25, kFloat});
}

template <typename T>
double load_as_double(std::string_view record, std::size_t at) {
  return static_cast<double>(load_le<T>(record, at));
}

}  // namespace

std::vector<FieldSpec> core_fields(int format) {
  if (format >= 6) {
    std::vector<FieldSpec> fields = core_14();
    if (format == 7 || format == 8 || format == 10) add_rgb(fields, 30);
    if (format == 8 || format == 10) fields.push_back({"nir", 36, kUShort});
    if (format == 9) add_wave_packet(fields, 30);
    if (format == 10) add_wave_packet(fields, 38);
    return fields;
  }
  std::vector<FieldSpec> fields = legacy_core();
  const bool gps = format == 1 || format == 3 || format == 4 || format == 5;
  if (gps) fields.push_back({"gps_time", 20, kDouble});
  if (format == 2) add_rgb(fields, 20);
  if (format == 3 || format == 5) add_rgb(fields, 28);
  if (format == 4) add_wave_packet(fields, 28);
  if (format == 5) add_wave_packet(fields, 34);
  return fields;
}

double decode_field(std::string_view record, const FieldSpec& field) {
  double value = 0.0;
  switch (field.data_type) {
    case kUChar:
      value = load_as_double<std::uint8_t>(record, field.offset);
      break;
    case kChar:
      value = load_as_double<std::int8_t>(record, field.offset);
      break;
    case kUShort:
      value = load_as_double<std::uint16_t>(record, field.offset);
      break;
    case kShort:
      value = load_as_double<std::int16_t>(record, field.offset);
      break;
    case kULong:
      value = load_as_double<std::uint32_t>(record, field.offset);
      break;
    case kLong:
      value = load_as_double<std::int32_t>(record, field.offset);
      break;
    case kULongLong:
      value = load_as_double<std::uint64_t>(record, field.offset);
      break;
    case kLongLong:
      value = load_as_double<std::int64_t>(record, field.offset);
      break;
    case kFloat:
      value = load_as_double<float>(record, field.offset);
      break;
    case kDouble:
      value = load_le<double>(record, field.offset);
      break;
    default:
      break;
  }
  if (field.mask != 0) {
    value = static_cast<double>((static_cast<unsigned>(value) >> field.shift) & field.mask);
  }
  return field.scaled ? value * field.scale + field.add : value;
}

ScalarType scalar_type_of(const FieldSpec& field) {
  if (field.scaled) return ScalarType::float64;
  switch (field.data_type) {
    case kUChar:
      return ScalarType::uint8;
    case kChar:
      return ScalarType::int8;
    case kUShort:
      return ScalarType::uint16;
    case kShort:
      return ScalarType::int16;
    case kULong:
      return ScalarType::uint32;
    case kLong:
      return ScalarType::int32;
    case kFloat:
      return ScalarType::float32;
    default:
      return ScalarType::float64;
  }
}

std::vector<VlrView> walk_vlrs(std::string_view block, std::uint32_t count) {
  std::vector<VlrView> vlrs;
  std::size_t at = 0;
  for (std::uint32_t i = 0; i < count && block.size() - at >= kVlrHeaderSize; ++i) {
    VlrView vlr;
    vlr.begin = at;
    const std::string_view user = block.substr(at + 2, 16);
    vlr.user_id = std::string(user.substr(0, user.find('\0')));
    vlr.record_id = load_le<std::uint16_t>(block, at + 18);
    vlr.payload = load_le<std::uint16_t>(block, at + 20);
    if (block.size() - at - kVlrHeaderSize < vlr.payload) break;
    vlrs.push_back(vlr);
    at += kVlrHeaderSize + vlr.payload;
  }
  return vlrs;
}

std::size_t extra_bytes_size(const ExtraBytesDescriptor& descriptor) {
  constexpr std::array<std::size_t, 11> kSizes = {0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  const std::uint8_t type = descriptor.data_type;
  if (type == kUndocumented) return descriptor.options;
  if (type <= kDouble) return kSizes[type];
  if (type <= 30) {  // deprecated arrays: types 11-20 of two, 21-30 of three members
    const std::size_t base = kSizes[(type - 1) % 10 + 1];
    return base * (type <= 20 ? 2 : 3);
  }
  return 0;
}

std::vector<ExtraBytesDescriptor> parse_descriptors(std::string_view payload) {
  std::vector<ExtraBytesDescriptor> descriptors;
  for (std::size_t at = 0; payload.size() - at >= kDescriptorSize; at += kDescriptorSize) {
    ExtraBytesDescriptor d;
    d.raw = std::string(payload.substr(at, kDescriptorSize));
    d.data_type = static_cast<std::uint8_t>(d.raw[2]);
    d.options = static_cast<std::uint8_t>(d.raw[3]);
    const std::string_view name = std::string_view(d.raw).substr(4, 32);
    d.name = std::string(name.substr(0, name.find('\0')));
    if (d.options & 0x08) d.scale = load_le<double>(d.raw, 112);
    if (d.options & 0x10) d.offset = load_le<double>(d.raw, 136);
    descriptors.push_back(std::move(d));
  }
  return descriptors;
}

std::string make_descriptor(std::uint8_t data_type, std::string_view name,
                            std::string_view description) {
  std::string raw(kDescriptorSize, '\0');  // reserved, unused and deprecated fields are zero
  raw[2] = static_cast<char>(data_type);
  raw.replace(4, std::min<std::size_t>(name.size(), 32), name.substr(0, 32));
  raw.replace(160, std::min<std::size_t>(description.size(), 32), description.substr(0, 32));
  return raw;
}

}  // namespace vbnoise::io::detail::las
