// LAS writer: LAS 1.4 (R15), uncompressed. A cloud read from LAS (PointCloud::las) keeps its
// point data record format and every record byte for byte, its header fields (file source ID,
// global encoding, GUID, system identifier, scale, offset), its VLRs (CRS included) and its
// EVLRs; the cloud's scalars that are not already fields of those records are appended to each
// record as extra bytes, described in a new Extra Bytes VLR after the input's own descriptors.
// Any other cloud is written as format 6 (7 with red/green/blue, 8 with nir too): scalars named
// as LAS fields fill them, the rest become extra bytes, and so do normals (nx, ny, nz). Written
// atomically.
#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <limits>
#include <set>

#include "formats.hpp"
#include "las_format.hpp"

namespace vbnoise::io::detail {
namespace {

using namespace las;

/// What goes into the file, before the header is filled in.
struct LasLayout {
  std::string header;                    // 375 bytes; the writer fills the counts and sizes
  std::string vlrs;                      // every VLR but the Extra Bytes one
  std::uint32_t vlr_count = 0;           // VLRs in `vlrs`
  std::vector<std::string> descriptors;  // 192 bytes each, in record order
  std::string records;                   // point records before the new extra bytes
  std::size_t record_length = 0;         // bytes per record in `records`
  int point_format = 0;
  std::string evlrs;                  // EVLRs (and waveform data) to copy after the points
  std::uint64_t old_records_end = 0;  // where `evlrs` started in the input (0: no input)
  std::array<double, 3> scale{}, offset{};
};

std::uint8_t data_type_of(ScalarType type) {
  switch (type) {
    case ScalarType::int8:
      return kChar;
    case ScalarType::uint8:
      return kUChar;
    case ScalarType::int16:
      return kShort;
    case ScalarType::uint16:
      return kUShort;
    case ScalarType::int32:
      return kLong;
    case ScalarType::uint32:
      return kULong;
    case ScalarType::float32:
      return kFloat;
    case ScalarType::float64:
      return kDouble;
  }
  return kDouble;
}

std::size_t size_of(std::uint8_t data_type) {
  return extra_bytes_size(ExtraBytesDescriptor{data_type, 0, {}, 1.0, 0.0, {}});
}

/// Writes `value` as `data_type` at `at`; integers are rounded and clamped, NaN becomes 0.
void encode(std::string& bytes, std::size_t at, std::uint8_t data_type, double value) {
  auto integer = [&](auto zero) {
    using T = decltype(zero);
    const double v = std::isnan(value) ? 0.0 : std::round(value);
    const double lo = static_cast<double>(std::numeric_limits<T>::lowest());
    const double hi = static_cast<double>(std::numeric_limits<T>::max());
    store_le<T>(bytes, at, static_cast<T>(std::clamp(v, lo, hi)));
  };
  switch (data_type) {
    case kUChar:
      integer(std::uint8_t{});
      break;
    case kChar:
      integer(std::int8_t{});
      break;
    case kUShort:
      integer(std::uint16_t{});
      break;
    case kShort:
      integer(std::int16_t{});
      break;
    case kULong:
      integer(std::uint32_t{});
      break;
    case kLong:
      integer(std::int32_t{});
      break;
    case kFloat:
      store_le<float>(bytes, at, static_cast<float>(value));
      break;
    default:
      store_le<double>(bytes, at, value);
      break;
  }
}

// ---------------------------------------------------------------- from a LAS input

/// The input's descriptors when they match its records, plus a data_type 0 descriptor for
/// extra bytes they leave undocumented (R15 4.2: options then holds the byte count).
std::vector<std::string> source_descriptors(const LasSource& source,
                                            const std::vector<ExtraBytesDescriptor>& parsed) {
  const std::size_t available = source.record_length - source.extra_bytes_at;
  std::vector<std::string> kept;
  std::size_t described = 0;
  for (const ExtraBytesDescriptor& d : parsed) {
    described += extra_bytes_size(d);
    kept.push_back(d.raw);
  }
  if (described > available) {  // an "extra bytes mismatch" invalidates the VLR
    kept.clear();
    described = 0;
  }
  for (std::size_t left = available - described; left > 0;) {
    const std::size_t chunk = std::min<std::size_t>(left, 255);
    std::string raw = make_descriptor(kUndocumented, "", "");
    raw[3] = static_cast<char>(chunk);
    kept.push_back(raw);
    left -= chunk;
  }
  return kept;
}

LasLayout layout_from_source(const LasSource& source, std::set<std::string>& field_names) {
  LasLayout layout;
  layout.header = std::string(kHeaderSize14, '\0');
  layout.header.replace(0, kMinHeaderSize, source.header.substr(0, kMinHeaderSize));
  const std::uint32_t count = load_le<std::uint32_t>(source.header, kVlrCountAt);
  std::vector<ExtraBytesDescriptor> parsed;
  for (const VlrView& vlr : walk_vlrs(source.vlrs, count)) {
    const std::string_view whole =
        std::string_view(source.vlrs).substr(vlr.begin, kVlrHeaderSize + vlr.payload);
    if (vlr.user_id == "LASF_Spec" && vlr.record_id == kExtraBytesRecordId) {
      parsed = parse_descriptors(whole.substr(kVlrHeaderSize));
      continue;  // replaced by the merged descriptors
    }
    layout.vlrs += whole;
    ++layout.vlr_count;
  }
  layout.descriptors = source_descriptors(source, parsed);
  for (const ExtraBytesDescriptor& d : parsed) field_names.insert(d.name);
  for (const FieldSpec& f : core_fields(source.point_format)) field_names.insert(f.name);
  layout.records = source.records;
  layout.record_length = source.record_length;
  layout.point_format = source.point_format;
  layout.evlrs = source.evlrs;
  layout.old_records_end = source.header.size() + source.vlrs.size() + source.records.size();
  for (std::size_t axis = 0; axis < 3; ++axis) {
    layout.scale[axis] = load_le<double>(source.header, kScaleAt + 8 * axis);
    layout.offset[axis] = load_le<double>(source.header, kOffsetAt + 8 * axis);
  }
  return layout;
}

// ---------------------------------------------------------------- from any other cloud

int format_for(const PointCloud& cloud) {
  const bool rgb =
      cloud.find_scalar("red") && cloud.find_scalar("green") && cloud.find_scalar("blue");
  if (rgb && cloud.find_scalar("nir")) return 8;
  return rgb ? 7 : 6;
}

/// Offset at the bounding-box centre and a power-of-ten scale that keeps the whole box inside
/// int32 with the finest step.
void choose_scale(const PointCloud& cloud, LasLayout& layout) {
  Eigen::Vector3d lo = cloud.positions[0], hi = cloud.positions[0];
  for (const Eigen::Vector3d& p : cloud.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (int axis = 0; axis < 3; ++axis) {
    const double half = std::max((hi[axis] - lo[axis]) / 2, 1e-300);
    layout.offset[axis] = (lo[axis] + hi[axis]) / 2;
    layout.scale[axis] = std::pow(10.0, std::ceil(std::log10(half / (1u << 30))));
  }
}

void encode_positions(const PointCloud& cloud, LasLayout& layout) {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const double raw =
          std::round((cloud.positions[i][axis] - layout.offset[axis]) / layout.scale[axis]);
      store_le<std::int32_t>(layout.records, i * layout.record_length + 4 * axis,
                             static_cast<std::int32_t>(raw));
    }
  }
}

void encode_core_field(const PointCloud& cloud, const FieldSpec& spec, LasLayout& layout) {
  const ScalarField* field = cloud.find_scalar(spec.name);
  const bool one_return = spec.name == "return_number" || spec.name == "number_of_returns";
  if (field == nullptr && !one_return) return;  // zero, as the records start
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double value = field ? field->values[i] : 1.0;  // a single return by default
    const std::size_t at = i * layout.record_length + spec.offset;
    if (spec.mask == 0) {
      encode(layout.records, at, spec.data_type, value);
      continue;
    }
    const auto bits = static_cast<unsigned>(std::isnan(value) ? 0.0 : value) & spec.mask;
    layout.records[at] =
        static_cast<char>(static_cast<unsigned char>(layout.records[at]) | (bits << spec.shift));
  }
}

LasLayout layout_from_fields(const PointCloud& cloud, std::set<std::string>& field_names) {
  LasLayout layout;
  layout.header = std::string(kHeaderSize14, '\0');
  layout.header.replace(0, 4, "LASF");
  store_le<std::uint16_t>(layout.header, 6, 0x10);  // global encoding: WKT (formats 6-10)
  layout.point_format = format_for(cloud);
  layout.record_length = kMinRecordLength[layout.point_format];
  layout.records = std::string(cloud.size() * layout.record_length, '\0');
  choose_scale(cloud, layout);
  encode_positions(cloud, layout);
  for (const FieldSpec& spec : core_fields(layout.point_format)) {
    encode_core_field(cloud, spec, layout);
    field_names.insert(spec.name);
  }
  return layout;
}

/// The cloud's scalars, plus its normals as the float extra bytes nx, ny, nz (LAS has no
/// normal field).
std::vector<ScalarField> scalars_with_normals(const PointCloud& cloud) {
  std::vector<ScalarField> scalars = cloud.scalars;
  if (!cloud.has_normals()) return scalars;
  for (int axis = 0; axis < 3; ++axis) {
    ScalarField normal{std::string("n") + "xyz" [axis],
                       {},
                       ScalarType::float32,
                       std::string("normal ") + "xyz"[axis]};
    for (const Eigen::Vector3d& n : cloud.normals) normal.values.push_back(n[axis]);
    scalars.push_back(std::move(normal));
  }
  return scalars;
}

// ---------------------------------------------------------------- the common part

/// Appends the scalars not in `field_names` to every record and describes them.
void append_extra_bytes(const std::filesystem::path& path, const PointCloud& cloud,
                        const std::set<std::string>& field_names, LasLayout& layout) {
  const std::vector<ScalarField> scalars = scalars_with_normals(cloud);
  std::vector<const ScalarField*> extras;
  std::size_t added = 0;
  for (const ScalarField& field : scalars) {
    if (field_names.count(field.name)) continue;
    if (field.name.empty() || field.name.size() > 32) {
      fail(path, fmt::format("cannot write: extra bytes name {} must have 1-32 characters",
                             quote_token(field.name)));
    }
    extras.push_back(&field);
    added += size_of(data_type_of(field.type));
    layout.descriptors.push_back(
        make_descriptor(data_type_of(field.type), field.name, field.description));
  }
  if (layout.record_length + added > std::numeric_limits<std::uint16_t>::max()) {
    fail(path, "cannot write: point records longer than 65535 bytes");
  }
  const std::size_t old_length = layout.record_length;
  const std::size_t new_length = old_length + added;
  std::string records(cloud.size() * new_length, '\0');
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    records.replace(i * new_length, old_length, layout.records, i * old_length, old_length);
    std::size_t at = i * new_length + old_length;
    for (const ScalarField* field : extras) {
      const std::uint8_t type = data_type_of(field->type);
      encode(records, at, type, field->values[i]);
      at += size_of(type);
    }
  }
  layout.records = std::move(records);
  layout.record_length = new_length;
}

std::string extra_bytes_vlr(const std::filesystem::path& path, const LasLayout& layout) {
  std::string payload;
  for (const std::string& d : layout.descriptors) payload += d;
  if (payload.size() > std::numeric_limits<std::uint16_t>::max()) {
    fail(path, "cannot write: too many extra bytes descriptors for one VLR");
  }
  std::string vlr(kVlrHeaderSize, '\0');
  vlr.replace(2, 9, "LASF_Spec");
  store_le<std::uint16_t>(vlr, 18, kExtraBytesRecordId);
  store_le<std::uint16_t>(vlr, 20, static_cast<std::uint16_t>(payload.size()));
  vlr.replace(22, 11, "Extra Bytes");
  return vlr + payload;
}

/// Returns per return number 1-15, read from the records.
std::array<std::uint64_t, 15> count_by_return(const LasLayout& layout) {
  std::array<std::uint64_t, 15> counts{};
  const FieldSpec spec = core_fields(layout.point_format)[1];  // return_number
  const std::string_view records = layout.records;
  for (std::size_t at = 0; at < records.size(); at += layout.record_length) {
    const auto number = static_cast<int>(decode_field(records.substr(at), spec));
    if (number >= 1 && number <= 15) ++counts[number - 1];
  }
  return counts;
}

void fill_bounds(const PointCloud& cloud, std::string& header) {
  for (int axis = 0; axis < 3; ++axis) {
    double lo = cloud.positions[0][axis], hi = lo;
    for (const Eigen::Vector3d& p : cloud.positions) {
      lo = std::min(lo, p[axis]);
      hi = std::max(hi, p[axis]);
    }
    store_le<double>(header, kBoundsAt + 16 * axis, hi);
    store_le<double>(header, kBoundsAt + 16 * axis + 8, lo);
  }
}

void fill_identity(std::string& header) {
  header[kVersionMajorAt] = 1;
  header[kVersionMinorAt] = 4;
  std::string software = std::string("vbnoise ") + VBNOISE_VERSION;
  software.resize(32, '\0');
  header.replace(58, 32, software);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  store_le<std::uint16_t>(header, 90, static_cast<std::uint16_t>(utc.tm_yday + 1));
  store_le<std::uint16_t>(header, 92, static_cast<std::uint16_t>(utc.tm_year + 1900));
}

void fill_counts(const LasLayout& layout, std::uint64_t count, std::string& header) {
  const std::array<std::uint64_t, 15> by_return = count_by_return(layout);
  const bool legacy =
      layout.point_format <= 5 && count <= std::numeric_limits<std::uint32_t>::max();
  // R15: the legacy counts are 0 for formats 6-10 (and past 2^32 points), else they match.
  store_le<std::uint32_t>(header, kLegacyPointCountAt,
                          legacy ? static_cast<std::uint32_t>(count) : 0);
  for (std::size_t r = 0; r < 5; ++r) {
    store_le<std::uint32_t>(header, kLegacyByReturnAt + 4 * r,
                            legacy ? static_cast<std::uint32_t>(by_return[r]) : 0);
  }
  store_le<std::uint64_t>(header, kPointCount14At, count);
  for (std::size_t r = 0; r < 15; ++r) {
    store_le<std::uint64_t>(header, kByReturn14At + 8 * r, by_return[r]);
  }
}

/// Moves the input's waveform and EVLR offsets to where its trailing bytes now start.
void fill_trailer_offsets(const LasLayout& layout, const std::string& source_header,
                          std::uint64_t records_end, std::string& header) {
  store_le<std::uint64_t>(header, kWaveformStartAt, 0);
  store_le<std::uint64_t>(header, kFirstEvlrAt, 0);
  store_le<std::uint32_t>(header, kEvlrCountAt, 0);
  if (layout.evlrs.empty()) return;
  const auto moved = [&](std::size_t at) {
    const auto old = load_le<std::uint64_t>(source_header, at);
    return old >= layout.old_records_end ? old - layout.old_records_end + records_end : 0;
  };
  store_le<std::uint64_t>(header, kWaveformStartAt, moved(kWaveformStartAt));
  if (source_header.size() >= kHeaderSize14) {
    store_le<std::uint64_t>(header, kFirstEvlrAt, moved(kFirstEvlrAt));
    store_le<std::uint32_t>(header, kEvlrCountAt,
                            load_le<std::uint32_t>(source_header, kEvlrCountAt));
  } else {  // LAS 1.3: the waveform data packet record is the one EVLR
    store_le<std::uint64_t>(header, kFirstEvlrAt, records_end);
    store_le<std::uint32_t>(header, kEvlrCountAt, 1);
  }
}

void validate_las(const std::filesystem::path& path, const PointCloud& cloud) {
  if (cloud.positions.empty()) fail(path, "cannot write: no points");
  if (cloud.has_normals() && cloud.normals.size() != cloud.size()) {
    fail(path,
         fmt::format("cannot write: {} normals for {} points", cloud.normals.size(), cloud.size()));
  }
  for (const ScalarField& field : cloud.scalars) {
    if (field.values.size() != cloud.size()) {
      fail(path, fmt::format("cannot write: scalar field {} has {} values for {} points",
                             field.name, field.values.size(), cloud.size()));
    }
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.positions[i].allFinite()) {
      fail(path, fmt::format("cannot write: non-finite coordinate at point {}", i));
    }
  }
}

}  // namespace

void write_las_file(const std::filesystem::path& path, const PointCloud& cloud) {
  validate_las(path, cloud);
  const bool from_source =
      cloud.las && cloud.las->records.size() == cloud.size() * cloud.las->record_length;
  std::set<std::string> field_names;
  LasLayout layout = from_source ? layout_from_source(*cloud.las, field_names)
                                 : layout_from_fields(cloud, field_names);
  append_extra_bytes(path, cloud, field_names, layout);
  const std::string eb_vlr = extra_bytes_vlr(path, layout);
  const std::uint64_t point_data_offset = kHeaderSize14 + layout.vlrs.size() + eb_vlr.size();
  if (point_data_offset > std::numeric_limits<std::uint32_t>::max()) {
    fail(path, "cannot write: VLRs too large for a 32-bit offset to point data");
  }
  std::string& header = layout.header;
  fill_identity(header);
  store_le<std::uint16_t>(header, kHeaderSizeAt, kHeaderSize14);
  store_le<std::uint32_t>(header, kPointDataOffsetAt,
                          static_cast<std::uint32_t>(point_data_offset));
  store_le<std::uint32_t>(header, kVlrCountAt, layout.vlr_count + 1);
  header[kPointFormatAt] = static_cast<char>(layout.point_format);
  store_le<std::uint16_t>(header, kRecordLengthAt,
                          static_cast<std::uint16_t>(layout.record_length));
  fill_counts(layout, cloud.size(), header);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    store_le<double>(header, kScaleAt + 8 * axis, layout.scale[axis]);
    store_le<double>(header, kOffsetAt + 8 * axis, layout.offset[axis]);
  }
  fill_bounds(cloud, header);
  fill_trailer_offsets(layout, from_source ? cloud.las->header : std::string(),
                       point_data_offset + layout.records.size(), header);
  write_file_atomically(path, {header, layout.vlrs, eb_vlr, layout.records, layout.evlrs});
}

}  // namespace vbnoise::io::detail
