// LAS writer: LAS 1.4 (R15), uncompressed. A cloud read from LAS (PointCloud::las) keeps its
// point data record format and every record byte for byte, its header fields (file source ID,
// global encoding, GUID, system identifier, scale, offset), its VLRs (CRS included) and its
// EVLRs; the cloud's scalars that are not already fields of those records are appended to each
// record as extra bytes, described in a new Extra Bytes VLR after the input's own descriptors.
// Any other cloud is written as format 6 (7 with red/green/blue, 8 with nir too): scalars named
// as LAS fields fill them, the rest become extra bytes, and so do normals (nx, ny, nz). Written
// atomically. The plan, the per-record encoder and the header are shared with the streamed
// output (point_stream.cpp), which must write the same bytes.
#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <limits>
#include <set>

#include "formats.hpp"
#include "las_format.hpp"

namespace vbnoise::io::detail {
namespace las {
namespace {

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

/// Calls f(T{}) with the C++ type T of an integer extra-bytes `data_type`; false (f not
/// called) for float and double.
template <typename F>
bool with_integer_type(std::uint8_t data_type, F&& f) {
  switch (data_type) {
    case kUChar:
      return f(std::uint8_t{}), true;
    case kChar:
      return f(std::int8_t{}), true;
    case kUShort:
      return f(std::uint16_t{}), true;
    case kShort:
      return f(std::int16_t{}), true;
    case kULong:
      return f(std::uint32_t{}), true;
    case kLong:
      return f(std::int32_t{}), true;
    default:
      return false;
  }
}

/// The range [lo, hi] of an integer extra-bytes `data_type`; false for float and double.
bool field_range(std::uint8_t data_type, double& lo, double& hi) {
  return with_integer_type(data_type, [&](auto zero) {
    using T = decltype(zero);
    lo = static_cast<double>(std::numeric_limits<T>::lowest());
    hi = static_cast<double>(std::numeric_limits<T>::max());
  });
}

/// Writes `value` as `data_type` at `out`; integers are rounded and clamped, NaN becomes 0.
void encode(char* out, std::uint8_t data_type, double value) {
  const bool integer = with_integer_type(data_type, [&](auto zero) {
    using T = decltype(zero);
    const double v = std::isnan(value) ? 0.0 : std::round(value);
    store_le<T>(out, static_cast<T>(std::clamp(v, double(std::numeric_limits<T>::lowest()),
                                               double(std::numeric_limits<T>::max()))));
  });
  if (integer) return;
  if (data_type == kFloat) {
    store_le<float>(out, static_cast<float>(value));
  } else {
    store_le<double>(out, value);
  }
}

// ---------------------------------------------------------------- from a LAS input

/// The input's descriptors as far as the reader takes them (extra_fields: up to the first of
/// no size or one that runs past the record), then data_type 0 descriptors for the extra bytes
/// left undocumented (R15 4.2: options then holds the byte count). `kept` is how many of
/// `parsed` there are. All had been dropped on a mismatch, and the fields the reader had taken
/// from the first ones were appended again, their bytes twice in each record.
std::vector<std::string> source_descriptors(const LasSource& source,
                                            const std::vector<ExtraBytesDescriptor>& parsed,
                                            std::size_t& kept) {
  const std::size_t available = source.record_length - source.extra_bytes_at;
  std::vector<std::string> descriptors;
  std::size_t described = 0;
  kept = 0;
  for (const ExtraBytesDescriptor& d : parsed) {
    const std::size_t size = extra_bytes_size(d);
    if (size == 0 || described + size > available) break;
    described += size;
    descriptors.push_back(d.raw);
    ++kept;
  }
  for (std::size_t left = available - described; left > 0;) {
    const std::size_t chunk = std::min<std::size_t>(left, 255);
    std::string raw = make_descriptor(kUndocumented, "", "");
    raw[3] = static_cast<char>(chunk);
    descriptors.push_back(raw);
    left -= chunk;
  }
  return descriptors;
}

/// Keeps the input's header fields, VLRs (but its Extra Bytes VLR, whose descriptors go to
/// `descriptors`) and EVLRs; the records start as the input's.
void plan_from_source(const LasSource& source, std::uint64_t count, LasPlan& plan,
                      std::vector<std::string>& descriptors, std::set<std::string>& field_names,
                      std::vector<FieldSpec>& source_extras) {
  plan.from_source = true;
  plan.header = std::string(kHeaderSize14, '\0');
  plan.header.replace(0, kMinHeaderSize, source.header.substr(0, kMinHeaderSize));
  const std::uint32_t vlr_count = load_le<std::uint32_t>(source.header, kVlrCountAt);
  std::vector<ExtraBytesDescriptor> parsed;
  bool seen_extra_bytes = false;
  for (const VlrView& vlr : walk_vlrs(source.vlrs, vlr_count)) {
    const std::string_view whole =
        std::string_view(source.vlrs).substr(vlr.begin, kVlrHeaderSize + vlr.payload);
    if (vlr.user_id == "LASF_Spec" && vlr.record_id == kExtraBytesRecordId) {
      // The first describes the records, as the reader takes it; a second (R15 allows one) is
      // dropped with it, so that a reader never finds two descriptions of the same bytes.
      if (!seen_extra_bytes) parsed = parse_descriptors(whole.substr(kVlrHeaderSize));
      seen_extra_bytes = true;
      continue;  // replaced by the merged descriptors
    }
    plan.vlrs += whole;
    ++plan.vlr_count;
  }
  std::size_t kept = 0;
  descriptors = source_descriptors(source, parsed, kept);
  // Names described again in the output: a scalar of one of them is not appended (a reader
  // would see one of two fields of a name). Dropped descriptors leave their bytes undocumented.
  parsed.resize(kept);
  for (const ExtraBytesDescriptor& d : parsed) field_names.insert(d.name);
  source_extras = extra_fields(parsed, source.extra_bytes_at, source.record_length);
  for (const FieldSpec& f : core_fields(source.point_format)) field_names.insert(f.name);
  plan.point_format = source.point_format;
  plan.base_length = source.record_length;
  plan.trailer = source.evlrs;
  plan.trailer_size = source.evlrs_size;
  plan.source_header = source.header;
  plan.source_records_end =
      source.header.size() + source.vlrs.size() + count * source.record_length;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    plan.scale[axis] = load_le<double>(source.header, kScaleAt + 8 * axis);
    plan.offset[axis] = load_le<double>(source.header, kOffsetAt + 8 * axis);
  }
}

// ---------------------------------------------------------------- from any other cloud

/// The first scalar named `name`, or -1.
int find_field(const std::vector<FieldInfo>& scalars, std::string_view name) {
  for (std::size_t i = 0; i < scalars.size(); ++i) {
    if (scalars[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

bool is_colour(std::string_view name) {
  return name == "red" || name == "green" || name == "blue" || name == "nir";
}

bool is_8_bit(ScalarType type) {
  return type == ScalarType::uint8 || type == ScalarType::int8;
}

int format_for(const std::vector<FieldInfo>& scalars) {
  const bool rgb = find_field(scalars, "red") >= 0 && find_field(scalars, "green") >= 0 &&
                   find_field(scalars, "blue") >= 0;
  if (rgb && find_field(scalars, "nir") >= 0) return 8;
  return rgb ? 7 : 6;
}

/// Offset at the bounding-box centre and a power-of-ten scale that keeps the whole box inside
/// int32 with the finest step.
void choose_scale(const PositionBounds& bounds, LasPlan& plan) {
  for (int axis = 0; axis < 3; ++axis) {
    // Halved before the sum: hi - lo or lo + hi of coordinates near +-1.8e308 overflows, and
    // an infinite scale or offset was written. Halving is exact, so other values are the same.
    const double half = std::max(bounds.hi[axis] / 2 - bounds.lo[axis] / 2, 1e-300);
    plan.offset[axis] = bounds.lo[axis] / 2 + bounds.hi[axis] / 2;
    plan.scale[axis] = std::pow(10.0, std::ceil(std::log10(half / (1u << 30))));
  }
}

/// Records of format 6-8: positions at a scale and offset chosen from `bounds`, the format's
/// fields from the scalars of the same name (return_number and number_of_returns default to 1).
void plan_from_fields(const std::vector<FieldInfo>& scalars, const PositionBounds& bounds,
                      LasPlan& plan, std::set<std::string>& field_names) {
  plan.header = std::string(kHeaderSize14, '\0');
  plan.header.replace(0, 4, "LASF");
  store_le<std::uint16_t>(plan.header, 6, 0x10);  // global encoding: WKT (formats 6-10)
  plan.point_format = format_for(scalars);
  plan.base_length = kMinRecordLength[plan.point_format];
  choose_scale(bounds, plan);
  for (const FieldSpec& spec : core_fields(plan.point_format)) {
    field_names.insert(spec.name);
    int field = find_field(scalars, spec.name);
    double factor = 1.0;
    // A LAS 1.0-1.3 format's scan_angle_rank (degrees) is the scan_angle of formats 6-10, in
    // units of 0.006 degrees (it was appended as an extra byte, the scan_angle left 0).
    if (spec.name == "scan_angle" && field < 0) {
      field = find_field(scalars, "scan_angle_rank");
      factor = 1.0 / 0.006;
      if (field >= 0) field_names.insert("scan_angle_rank");
    }
    // LAS colours are 16-bit: R15 asks 8-bit channels (a PLY's, a PCD's rgb, a text file's
    // 0-255) to be multiplied by 256, or viewers show them nearly black.
    if (field >= 0 && is_colour(spec.name) && is_8_bit(scalars[field].type)) factor = 256.0;
    const bool one_return = spec.name == "return_number" || spec.name == "number_of_returns";
    if (field < 0 && !one_return) continue;  // zero, as the records start
    int input = -1;                          // a single return by default
    if (field >= 0) {
      input = static_cast<int>(plan.inputs.size());
      plan.inputs.push_back(static_cast<std::size_t>(field));
    }
    plan.core.push_back({spec, input, factor});
  }
}

// ---------------------------------------------------------------- the common part

/// For a cloud from a LAS source, the records' own extra-bytes field that the scalar `f` of
/// `scalars` fills, or null when its values are the records' own. The reader gives one scalar
/// per field of the records (the format's, then the described extra bytes, in order): a scalar
/// of a name beyond as many as the records have is a new value of that field, as the sigma of
/// an estimate made again, and goes into the last extra bytes of the name, which must hold it:
/// float or double, unscaled. Anything else is refused (a reader would see two fields of one
/// name, or rounded values).
const FieldSpec* replaced_field(const std::filesystem::path& path, int point_format,
                                const std::vector<FieldInfo>& scalars, std::size_t f,
                                const std::vector<FieldSpec>& source_extras) {
  const std::string& name = scalars[f].name;
  std::size_t earlier = 0, in_records = 0;
  for (std::size_t g = 0; g < f; ++g) earlier += scalars[g].name == name ? 1 : 0;
  for (const FieldSpec& spec : core_fields(point_format)) in_records += spec.name == name ? 1 : 0;
  const FieldSpec* target = nullptr;
  for (const FieldSpec& spec : source_extras) {
    if (spec.name != name) continue;
    ++in_records;
    target = &spec;
  }
  if (earlier < in_records) return nullptr;
  const bool holds = target != nullptr && !target->scaled &&
                     (target->data_type == kFloat || target->data_type == kDouble);
  if (!holds) {
    fail(path, fmt::format("cannot write: {} is a field of the input's records that new values "
                           "cannot replace (only unscaled float or double extra bytes can be)",
                           name));
  }
  return target;
}

/// A new value of a described field makes its descriptor's no_data, min and max stale (R15
/// Table 24: options bits 0-2, and their bytes 40-111): on the descriptor of the extra bytes
/// that start at `offset` in the records, they are unset and zeroed; the rest is kept.
void forget_statistics(std::vector<std::string>& descriptors, std::size_t extra_bytes_at,
                       std::size_t offset) {
  std::size_t at = extra_bytes_at;
  for (std::string& raw : descriptors) {
    const std::size_t size = extra_bytes_size(parse_descriptors(raw).front());
    if (at == offset && size > 0) {
      raw[3] = static_cast<char>(raw[3] & ~0x07);
      std::fill(raw.begin() + 40, raw.begin() + 112, '\0');
      return;
    }
    at += size;
  }
}

/// Whether a scalar after `f` has its name: of scalars of one name, the last is written.
bool named_again(const std::vector<FieldInfo>& fields, std::size_t f) {
  for (std::size_t g = f + 1; g < fields.size(); ++g) {
    if (fields[g].name == fields[f].name) return true;
  }
  return false;
}

/// Appends to every record the scalars, then the normals (nx, ny, nz, float or with
/// `double_normals` double: LAS has no normal field), whose names are not in `field_names`, and
/// describes them; of several scalars of one name only the last. A new value of a field of the
/// source's records fills it instead (replaced_field).
void plan_extra_bytes(const std::filesystem::path& path, bool normals, bool double_normals,
                      const std::vector<FieldInfo>& scalars,
                      const std::set<std::string>& field_names,
                      const std::vector<FieldSpec>& source_extras, LasPlan& plan,
                      std::vector<std::string>& descriptors) {
  std::vector<FieldInfo> fields = scalars;
  if (normals) {
    for (int axis = 0; axis < 3; ++axis) {
      const std::string name = std::string("n") + "xyz"[axis];
      if (find_field(scalars, name) >= 0 && !field_names.count(name)) {
        // Two descriptors of one name: a reader would see only one of them.
        fail(path, fmt::format("cannot write: scalar field {} is the name of the normals' extra "
                               "bytes",
                               name));
      }
      const ScalarType type = double_normals ? ScalarType::float64 : ScalarType::float32;
      fields.push_back({name, type, std::string("normal ") + "xyz"[axis]});
    }
  }
  std::size_t added = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    const FieldInfo& field = fields[f];
    if (named_again(fields, f)) continue;
    if (field_names.count(field.name)) {
      const bool replaces = plan.from_source && f < scalars.size();
      if (const FieldSpec* spec =
              replaces ? replaced_field(path, plan.point_format, scalars, f, source_extras)
                       : nullptr) {
        plan.core.push_back({*spec, static_cast<int>(plan.inputs.size())});
        plan.inputs.push_back(f);
        forget_statistics(descriptors, kMinRecordLength[plan.point_format], spec->offset);
      }
      continue;
    }
    if (field.name.empty() || field.name.size() > 32) {
      fail(path, fmt::format("cannot write: extra bytes name {} must have 1-32 characters",
                             quote_token(field.name)));
    }
    // The descriptor's name is NUL-padded: "a\0b" would be read back as "a".
    if (field.name.find('\0') != std::string::npos) {
      fail(path, fmt::format("cannot write: extra bytes name {} holds a NUL character",
                             quote_token(field.name)));
    }
    const std::uint8_t type = data_type_of(field.type);
    plan.extras.push_back({type, plan.inputs.size()});
    plan.inputs.push_back(f);
    added += size_of(type);
    descriptors.push_back(make_descriptor(type, field.name, field.description));
  }
  if (plan.base_length + added > std::numeric_limits<std::uint16_t>::max()) {
    fail(path, "cannot write: point records longer than 65535 bytes");
  }
  plan.record_length = plan.base_length + added;
}

std::string extra_bytes_vlr(const std::filesystem::path& path,
                            const std::vector<std::string>& descriptors) {
  std::string payload;
  for (const std::string& d : descriptors) payload += d;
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

void fill_bounds(const PositionBounds& bounds, std::string& header) {
  for (int axis = 0; axis < 3; ++axis) {
    store_le<double>(header, kBoundsAt + 16 * axis, bounds.max[axis]);
    store_le<double>(header, kBoundsAt + 16 * axis + 8, bounds.min[axis]);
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

void fill_counts(int point_format, std::uint64_t count,
                 const std::array<std::uint64_t, 15>& by_return, std::string& header) {
  const bool legacy = point_format <= 5 && count <= std::numeric_limits<std::uint32_t>::max();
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
void fill_trailer_offsets(const LasPlan& plan, std::uint64_t records_end, std::string& header) {
  store_le<std::uint64_t>(header, kWaveformStartAt, 0);
  store_le<std::uint64_t>(header, kFirstEvlrAt, 0);
  store_le<std::uint32_t>(header, kEvlrCountAt, 0);
  if (plan.trailer_size == 0) return;
  const std::string& source_header = plan.source_header;
  const auto moved = [&](std::size_t at) -> std::uint64_t {
    // A header shorter than the field (an older version's, or a truncated one) has no offset.
    if (source_header.size() < at + sizeof(std::uint64_t)) return 0;
    const auto old = load_le<std::uint64_t>(source_header, at);
    // One past the input's end points at nothing: the output would have pointed past its own
    // end too, where a reader of its EVLRs fails.
    if (old < plan.source_records_end || old - plan.source_records_end >= plan.trailer_size) {
      return 0;
    }
    return old - plan.source_records_end + records_end;
  };
  store_le<std::uint64_t>(header, kWaveformStartAt, moved(kWaveformStartAt));
  if (source_header.size() >= kHeaderSize14) {
    const std::uint64_t first = moved(kFirstEvlrAt);
    store_le<std::uint64_t>(header, kFirstEvlrAt, first);
    store_le<std::uint32_t>(header, kEvlrCountAt,
                            first == 0 ? 0 : load_le<std::uint32_t>(source_header, kEvlrCountAt));
  } else {  // LAS 1.3: the waveform data packet record, when there is one, is the one EVLR
    const std::uint64_t waveform = moved(kWaveformStartAt);
    store_le<std::uint64_t>(header, kFirstEvlrAt, waveform);
    store_le<std::uint32_t>(header, kEvlrCountAt, waveform == 0 ? 0 : 1);
  }
}

}  // namespace

void PositionBounds::add(const Eigen::Vector3d& p) {
  if (empty) {
    lo = hi = p;
    for (int axis = 0; axis < 3; ++axis) min[axis] = max[axis] = p[axis];
    empty = false;
    return;
  }
  lo = lo.cwiseMin(p);
  hi = hi.cwiseMax(p);
  for (int axis = 0; axis < 3; ++axis) {
    min[axis] = std::min(min[axis], p[axis]);
    max[axis] = std::max(max[axis], p[axis]);
  }
}

void PositionBounds::add(const PositionBounds& later) {
  if (later.empty) return;
  if (empty) {
    *this = later;
    return;
  }
  lo = lo.cwiseMin(later.lo);
  hi = hi.cwiseMax(later.hi);
  for (int axis = 0; axis < 3; ++axis) {
    min[axis] = std::min(min[axis], later.min[axis]);
    max[axis] = std::max(max[axis], later.max[axis]);
  }
}

LasPlan make_las_plan(const std::filesystem::path& path, const LasSource* source,
                      std::uint64_t count, bool normals, bool double_normals,
                      const std::vector<FieldInfo>& scalars, const PositionBounds& bounds) {
  LasPlan plan;
  std::vector<std::string> descriptors;
  std::set<std::string> field_names;
  std::vector<FieldSpec> source_extras;
  if (source != nullptr) {
    plan_from_source(*source, count, plan, descriptors, field_names, source_extras);
  } else {
    plan_from_fields(scalars, bounds, plan, field_names);
  }
  plan_extra_bytes(path, normals, double_normals, scalars, field_names, source_extras, plan,
                   descriptors);
  plan.vlrs += extra_bytes_vlr(path, descriptors);
  ++plan.vlr_count;
  if (kHeaderSize14 + plan.vlrs.size() > std::numeric_limits<std::uint32_t>::max()) {
    fail(path, "cannot write: VLRs too large for a 32-bit offset to point data");
  }
  return plan;
}

namespace {

/// The integer LAS fields that hold a measured quantity, rounded when written.
bool is_measure(std::string_view name) {
  for (const char* measure : {"intensity", "scan_angle", "red", "green", "blue", "nir"}) {
    if (name == measure) return true;
  }
  return false;
}

}  // namespace

void check_las_values(const std::filesystem::path& path, const LasPlan& plan, const double* values,
                      std::uint64_t point) {
  for (const LasPlan::CoreFill& fill : plan.core) {
    if (fill.input < 0) continue;
    const double value = values[fill.input] * fill.factor;
    const FieldSpec& spec = fill.spec;
    double lo = 0.0, hi = 0.0;
    if (spec.mask != 0) {
      hi = spec.mask;
    } else if (!field_range(spec.data_type, lo, hi)) {
      continue;  // a float or double field takes any value
    }
    const double rounded = std::round(value);
    if (!(rounded >= lo && rounded <= hi)) {
      fail(path, fmt::format("cannot write: {} {} at point {} is outside the LAS field's range "
                             "[{}, {}]",
                             spec.name, value, point, lo, hi));
    }
    // A code (a class, a return number, a flag, a source ID) has no nearest integer: 2.5 became
    // class 3, silently. A measure (PCL's float intensity, a colour) is rounded, as LAS stores it.
    if (value != rounded && fill.factor == 1.0 && !is_measure(spec.name)) {
      fail(path, fmt::format("cannot write: {} {} at point {} is no integer, and the LAS field "
                             "holds codes (rename the field to keep it as an extra byte)",
                             spec.name, value, point));
    }
  }
}

void encode_las_record(const LasPlan& plan, std::string_view base, const Eigen::Vector3d& position,
                       const double* values, char* out) {
  if (plan.from_source) {
    std::memcpy(out, base.data(), plan.base_length);
  } else {
    std::memset(out, 0, plan.base_length);
    for (int axis = 0; axis < 3; ++axis) {
      const double raw = std::round((position[axis] - plan.offset[axis]) / plan.scale[axis]);
      store_le<std::int32_t>(out + 4 * axis, static_cast<std::int32_t>(raw));
    }
  }
  for (const LasPlan::CoreFill& fill : plan.core) {
    const double value = fill.input >= 0 ? values[fill.input] * fill.factor : 1.0;
    char* at = out + fill.spec.offset;
    if (fill.spec.mask == 0) {
      encode(at, fill.spec.data_type, value);
      continue;
    }
    // check_las_values keeps the value in [0, mask]; a NaN or a wider value is masked.
    const auto bits =
        static_cast<unsigned>(std::isnan(value) ? 0.0 : std::round(value)) & fill.spec.mask;
    *at = static_cast<char>(static_cast<unsigned char>(*at) | (bits << fill.spec.shift));
  }
  char* at = out + plan.base_length;
  for (const LasPlan::ExtraFill& extra : plan.extras) {
    encode(at, extra.data_type, values[extra.input]);
    at += size_of(extra.data_type);
  }
}

void count_returns(int point_format, std::string_view records, std::size_t record_length,
                   std::array<std::uint64_t, 15>& by_return) {
  const FieldSpec spec = core_fields(point_format)[1];  // return_number
  for (std::size_t at = 0; at < records.size(); at += record_length) {
    const auto number = static_cast<int>(decode_field(records.substr(at), spec));
    if (number >= 1 && number <= 15) ++by_return[number - 1];
  }
}

std::string las_head(const LasPlan& plan, std::uint64_t count, const PositionBounds& bounds,
                     const std::array<std::uint64_t, 15>& by_return) {
  const std::uint64_t point_data_offset = kHeaderSize14 + plan.vlrs.size();
  std::string header = plan.header;
  fill_identity(header);
  store_le<std::uint16_t>(header, kHeaderSizeAt, kHeaderSize14);
  store_le<std::uint32_t>(header, kPointDataOffsetAt,
                          static_cast<std::uint32_t>(point_data_offset));
  store_le<std::uint32_t>(header, kVlrCountAt, plan.vlr_count);
  header[kPointFormatAt] = static_cast<char>(plan.point_format);
  store_le<std::uint16_t>(header, kRecordLengthAt, static_cast<std::uint16_t>(plan.record_length));
  fill_counts(plan.point_format, count, by_return, header);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    store_le<double>(header, kScaleAt + 8 * axis, plan.scale[axis]);
    store_le<double>(header, kOffsetAt + 8 * axis, plan.offset[axis]);
  }
  fill_bounds(bounds, header);
  fill_trailer_offsets(plan, point_data_offset + count * plan.record_length, header);
  return header + plan.vlrs;
}

}  // namespace las

namespace {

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

namespace {

/// What writing `cloud` as LAS takes: the record plan, and per point the values it encodes.
struct LasWrite {
  las::LasPlan plan;
  las::PositionBounds bounds;
  bool from_source = false;  // the records of cloud.las are kept
  std::size_t added = 0;     // scalars after the cloud's, NaN everywhere (a check's)

  /// The values of point i that the plan encodes, in plan.inputs order.
  void values_of(const PointCloud& cloud, std::size_t i, std::vector<double>& values) const {
    const std::size_t scalars = cloud.scalars.size();
    values.resize(plan.inputs.size());
    for (std::size_t v = 0; v < plan.inputs.size(); ++v) {
      const std::size_t input = plan.inputs[v];
      if (input < scalars) {
        values[v] = cloud.scalars[input].values[i];
      } else if (input < scalars + added) {
        values[v] = std::numeric_limits<double>::quiet_NaN();
      } else {
        values[v] = cloud.normals[i][input - scalars - added];
      }
    }
  }
};

/// The plan for `cloud` with the scalars `added` after its own, with every refusal that does not
/// need the records written: the cloud's shape, the names, and each point's values against its
/// LAS field (the added ones NaN).
LasWrite plan_las_write(const std::filesystem::path& path, const PointCloud& cloud,
                        const std::vector<FieldInfo>& added = {}) {
  using namespace las;
  validate_las(path, cloud);
  LasWrite write;
  write.from_source =
      cloud.las && cloud.las->records.size() == cloud.size() * cloud.las->record_length;
  write.added = added.size();
  for (const Eigen::Vector3d& p : cloud.positions) write.bounds.add(p);
  std::vector<FieldInfo> scalars;
  for (const ScalarField& field : cloud.scalars) {
    scalars.push_back({field.name, field.type, field.description});
  }
  scalars.insert(scalars.end(), added.begin(), added.end());
  write.plan = make_las_plan(path, write.from_source ? cloud.las.get() : nullptr, cloud.size(),
                             cloud.has_normals(), cloud.double_normals, scalars, write.bounds);
  std::vector<double> values;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    write.values_of(cloud, i, values);
    check_las_values(path, write.plan, values.data(), i);
  }
  return write;
}

}  // namespace

void check_las_file(const std::filesystem::path& path, const PointCloud& cloud,
                    const std::vector<FieldInfo>& added) {
  plan_las_write(path, cloud, added);
}

void write_las_file(const std::filesystem::path& path, const PointCloud& cloud) {
  using namespace las;
  const LasWrite write = plan_las_write(path, cloud);
  const LasPlan& plan = write.plan;
  const PositionBounds& bounds = write.bounds;
  const bool from_source = write.from_source;
  std::string records(cloud.size() * plan.record_length, '\0');
  std::vector<double> values;
  const std::size_t source_length = from_source ? cloud.las->record_length : 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    write.values_of(cloud, i, values);
    const std::string_view base =
        from_source ? std::string_view(cloud.las->records).substr(i * source_length, source_length)
                    : std::string_view();
    encode_las_record(plan, base, cloud.positions[i], values.data(),
                      records.data() + i * plan.record_length);
  }
  std::array<std::uint64_t, 15> by_return{};
  count_returns(plan.point_format, records, plan.record_length, by_return);
  write_file_atomically(path,
                        {las_head(plan, cloud.size(), bounds, by_return), records, plan.trailer});
}

}  // namespace vbnoise::io::detail
