// Private to the LAS reader and writer: the byte layout of LAS 1.0-1.4 (ASPRS LAS 1.4 R15), the
// per-format point fields, VLR walking and the Extra Bytes descriptors (LASF_Spec record 4).
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "formats.hpp"
#include "vbnoise/point_cloud.hpp"

namespace vbnoise::io::detail::las {

// Byte offsets in the public header block (R15 Table 3; identical in all versions up to 1.4's
// additions).
constexpr std::size_t kGlobalEncodingAt = 6;  // uint16
constexpr std::size_t kVersionMajorAt = 24;
constexpr std::size_t kVersionMinorAt = 25;
constexpr std::size_t kHeaderSizeAt = 94;
constexpr std::size_t kPointDataOffsetAt = 96;
constexpr std::size_t kVlrCountAt = 100;
constexpr std::size_t kPointFormatAt = 104;
constexpr std::size_t kRecordLengthAt = 105;
constexpr std::size_t kLegacyPointCountAt = 107;
constexpr std::size_t kLegacyByReturnAt = 111;  // uint32[5]
constexpr std::size_t kScaleAt = 131;           // x, y, z doubles
constexpr std::size_t kOffsetAt = 155;          // x, y, z doubles
constexpr std::size_t kBoundsAt = 179;          // max x, min x, max y, min y, max z, min z
constexpr std::size_t kWaveformStartAt = 227;   // uint64, LAS 1.3+
constexpr std::size_t kFirstEvlrAt = 235;       // uint64, LAS 1.4
constexpr std::size_t kEvlrCountAt = 243;       // uint32, LAS 1.4
constexpr std::size_t kPointCount14At = 247;    // uint64, LAS 1.4
constexpr std::size_t kByReturn14At = 255;      // uint64[15], LAS 1.4
constexpr std::size_t kMinHeaderSize = 227;     // LAS 1.0-1.2
constexpr std::size_t kHeaderSize13 = 235;
constexpr std::size_t kHeaderSize14 = 375;

constexpr std::size_t kVlrHeaderSize = 54;
constexpr std::size_t kExtraBytesRecordId = 4;
constexpr std::size_t kDescriptorSize = 192;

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

template <typename T>
void store_le(std::string& bytes, std::size_t at, T value) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  std::memcpy(bytes.data() + at, raw.data(), sizeof(T));
}

template <typename T>
void store_le(char* out, T value) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  std::memcpy(out, raw.data(), sizeof(T));
}

/// Extra-bytes data_type codes (R15 Table 24), used for the core fields too.
enum DataType : std::uint8_t {
  kUndocumented = 0,
  kUChar = 1,
  kChar = 2,
  kUShort = 3,
  kShort = 4,
  kULong = 5,
  kLong = 6,
  kULongLong = 7,
  kLongLong = 8,
  kFloat = 9,
  kDouble = 10,
};

/// One scalar of a point record: `data_type` at byte `offset`, then (value >> shift) & mask
/// when mask is not 0 (bit fields), then value * scale + add when scaled (extra bytes).
struct FieldSpec {
  std::string name;
  std::size_t offset = 0;
  std::uint8_t data_type = kUChar;
  int shift = 0;
  unsigned mask = 0;
  bool scaled = false;
  double scale = 1.0;
  double add = 0.0;
};

/// The fields of point data record format `format` (0-10), in record order.
std::vector<FieldSpec> core_fields(int format);

/// One VLR: where its payload starts in the VLR block and its identification.
struct VlrView {
  std::string user_id;  // up to 16 characters, NULs stripped
  std::uint16_t record_id = 0;
  std::size_t begin = 0;    // offset of its 54-byte header in the VLR block
  std::size_t payload = 0;  // bytes after its header
};

/// The VLRs of a VLR block, as many as fit whole (a malformed chain ends the list).
std::vector<VlrView> walk_vlrs(std::string_view block, std::uint32_t count);

/// An Extra Bytes descriptor, as far as reading and writing need it.
struct ExtraBytesDescriptor {
  std::uint8_t data_type = 0;  // 0 undocumented, 1-10 scalar types, 11-30 deprecated arrays
  std::uint8_t options = 0;    // bit 3 scale, bit 4 offset; for type 0 the byte count
  std::string name;            // up to 32 characters
  double scale = 1.0;
  double offset = 0.0;
  std::string raw;  // the 192 bytes as read (kept verbatim by the writer)
};

/// Bytes of one value of `descriptor` in a record (0 for a reserved type).
std::size_t extra_bytes_size(const ExtraBytesDescriptor& descriptor);

/// Parses a record 4 payload into descriptors (a trailing partial descriptor is ignored).
std::vector<ExtraBytesDescriptor> parse_descriptors(std::string_view payload);

/// A fresh descriptor of type float (9) or double (10) with `name` and `description`.
std::string make_descriptor(std::uint8_t data_type, std::string_view name,
                            std::string_view description);

/// The value of `field` in `record`.
double decode_field(std::string_view record, const FieldSpec& field);

/// How a field is kept in memory and written to PLY: the matching ScalarType; 8-byte integers
/// and scaled values become float64.
ScalarType scalar_type_of(const FieldSpec& field);

// ---- reading (las.cpp)

/// The public header block, as far as the reader needs it.
struct LasHeader {
  int version_minor = 0;              // 1.x
  std::size_t header_size = 0;        // bytes of the public header block
  std::size_t point_data_offset = 0;  // first byte of the first record
  int point_format = 0;               // point data record format, 0-10
  std::size_t record_length = 0;      // bytes per record
  std::uint64_t point_count = 0;      // the 1.4 64-bit count when set, else the legacy one
  std::array<double, 3> scale{};      // x, y, z
  std::array<double, 3> offset{};     // x, y, z
  std::uint64_t records_limit = 0;    // where the records must end: the internal waveform data or
                                    // the first EVLR the header points to, else 0 (the file's end)
};

/// Checks and parses the public header block. `bytes`: the file's first bytes, at least
/// min(file_size, max(375, offset to point data)) of them; `file_size`: the whole file's size.
LasHeader parse_header(const std::filesystem::path& path, std::string_view bytes,
                       std::uint64_t file_size);

/// Throws "contains no points", "truncated point data: header declares N points, file holds M",
/// and an error when the declared records run into the waveform data or the first EVLR.
void check_point_count(const std::filesystem::path& path, const LasHeader& header,
                       std::uint64_t file_size);

/// Every field of a record: the format's own, then each described extra byte that fits the
/// record (undocumented and deprecated array extra bytes are stepped over, kept raw only).
/// `bytes` as for parse_header.
/// The numeric extra bytes that `descriptors` describe in records of `record_length` bytes whose
/// extra bytes start at `at` (the first that does not fit ends them).
std::vector<FieldSpec> extra_fields(const std::vector<ExtraBytesDescriptor>& descriptors,
                                    std::size_t at, std::size_t record_length);

std::vector<FieldSpec> record_fields(std::string_view bytes, const LasHeader& header);

/// The normals among `fields`: when the extra bytes nx, ny and nz are each there once (what the
/// writer names the normals, as PLY does), they are taken out of `fields` and returned in axis
/// order; otherwise `fields` is left as it is and the result is empty.
std::vector<FieldSpec> take_normal_fields(std::vector<FieldSpec>& fields);

/// The position of a record: X, Y, Z (int32) * scale + offset.
Eigen::Vector3d decode_position(std::string_view record, const LasHeader& header);

/// The file's parts verbatim, for the LAS writer: `bytes` as for parse_header, `records` the
/// point records (or none) and, from LAS 1.3 on, the `trailer_size` bytes after the records:
/// `trailer` holds them, or is empty when the writer copies them from the file.
std::shared_ptr<LasSource> make_source(std::string_view bytes, const LasHeader& header,
                                       std::string records, std::string_view trailer,
                                       std::uint64_t trailer_size);

// ---- writing (las_writer.cpp)

/// The positions' bounds as write_las folds them, point by point in point order (both folds
/// are kept, so that a streamed pass gives the in-memory writer's doubles bit for bit).
struct PositionBounds {
  Eigen::Vector3d lo, hi;       // cwiseMin / cwiseMax: the scale and offset of a new file
  std::array<double, 3> min{};  // std::min per axis: the header's minimum x, y, z
  std::array<double, 3> max{};  // std::max per axis: the header's maximum x, y, z
  bool empty = true;            // no point added yet
  void add(const Eigen::Vector3d& p);
  /// The points of `later`, which follow these in point order: the same bounds, bit for bit,
  /// as adding them one by one (each fold keeps one of its operands, by position, on ties).
  void add(const PositionBounds& later);
};

/// How write_las lays out a file: its records (the input's bytes kept, or point format 6-8
/// made from positions and fields), the extra bytes appended to each, and the parts around them.
struct LasPlan {
  /// A field set from a value: the format's (records made from fields), or an extra-bytes field
  /// of the records a later scalar of its name replaces (records from a source).
  struct CoreFill {
    FieldSpec spec;       // where and how
    int input;            // index in `inputs`, or -1: the value 1.0 (a single return)
    double factor = 1.0;  // the value written is the input times this (a unit's change)
  };
  /// An appended extra-bytes value.
  struct ExtraFill {
    std::uint8_t data_type;  // extra-bytes data_type code (1-10)
    std::size_t input;       // index in `inputs`
  };
  bool from_source = false;                 // records begin with the input's record bytes
  int point_format = 0;                     // point data record format written
  std::size_t base_length = 0;              // bytes of a record before the appended extras
  std::size_t record_length = 0;            // bytes of a record written
  std::array<double, 3> scale{}, offset{};  // of the X, Y, Z written
  std::vector<std::size_t> inputs;          // values a record takes: a scalar's index, or
                                            // scalars.size() + axis for a normal coordinate
  std::vector<CoreFill> core;               // from fields: the format's fields that are set
  std::vector<ExtraFill> extras;            // the appended extra bytes, in record order
  std::string header;                       // 375 bytes, completed by las_head
  std::string vlrs;                         // the kept VLRs, then the Extra Bytes VLR
  std::uint32_t vlr_count = 0;              // VLRs in `vlrs`
  std::string trailer;                      // the input's EVLRs and waveforms, after the records
  std::uint64_t trailer_size = 0;           // their bytes (trailer is empty when streamed)
  std::string source_header;                // the input's header block (none: from fields)
  std::uint64_t source_records_end = 0;     // where `trailer` started in the input
};

/// The plan of write_las for `count` points with `normals` (as doubles with `double_normals`,
/// else floats) and `scalars` (in the cloud's order): from `source` (its records kept) or, when
/// null, from the fields (`bounds` set the scale). Throws the writer's "cannot write: ..."
/// errors (extra bytes names, record or VLR sizes).
LasPlan make_las_plan(const std::filesystem::path& path, const LasSource* source,
                      std::uint64_t count, bool normals, bool double_normals,
                      const std::vector<FieldInfo>& scalars, const PositionBounds& bounds);

/// Throws the writer's "cannot write: ..." error when a value of point `point` (one per
/// plan.inputs) does not fit the format's field it fills once rounded (NaN, a return number of
/// 16, a classification of 300): records made from fields only.
void check_las_values(const std::filesystem::path& path, const LasPlan& plan, const double* values,
                      std::uint64_t point);

/// Writes one record (plan.record_length bytes) at `out`: `base` is the input record (from a
/// source), `values` holds one value per plan.inputs.
void encode_las_record(const LasPlan& plan, std::string_view base, const Eigen::Vector3d& position,
                       const double* values, char* out);

/// Adds the return numbers (1-15) of `records` of `point_format` to `by_return`.
void count_returns(int point_format, std::string_view records, std::size_t record_length,
                   std::array<std::uint64_t, 15>& by_return);

/// The bytes before the records: the public header block (identity, sizes, counts, scale,
/// offset, `bounds`, EVLR offsets; the creation date is today's), then the VLRs.
std::string las_head(const LasPlan& plan, std::uint64_t count, const PositionBounds& bounds,
                     const std::array<std::uint64_t, 15>& by_return);

}  // namespace vbnoise::io::detail::las
