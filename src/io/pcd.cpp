// PCD reader (Point Cloud Library format), header versions 0.7 and the older .5/.6.
//
// Header: one keyword per line, '#' comment lines and blank lines skipped, keywords
// case-insensitive and in any order, each at most once, ending with the DATA line:
//   VERSION    optional (0.5-0.7); VIEWPOINT optional and ignored.
//   FIELDS     required (COLUMNS, its .5 name, is accepted).
//   SIZE TYPE  one value per field; TYPE I (signed), U (unsigned) or F (float) with SIZE 1, 2, 4,
//              8 for I/U and 4, 8 for F. Required by VERSION 0.7; an older header without both
//              gets F4 for every field, as PCL reads it.
//   COUNT      optional, one value per field, default 1.
//   WIDTH HEIGHT  optional, as PCL reads them whatever the VERSION: without both the cloud is
//              WIDTH = POINTS, HEIGHT = 1; HEIGHT defaults to 1; a HEIGHT without WIDTH is an
//              error. POINTS (required) must equal WIDTH * HEIGHT.
//   DATA       ascii | binary | binary_compressed; the body starts right after this line.
// Fields: x, y, z are required (COUNT 1, any type). normal_x, normal_y, normal_z become the
// normals when all three are present with COUNT 1 (one or two of them are kept as scalars, as
// PLY's nx ny nz are). Every other field with COUNT 1 is kept as a ScalarField named as in the
// file, in file order. Skipped: fields with COUNT > 1 (FPFH and other histograms), padding
// fields named `_`. `rgb` and `rgba` (a colour packed into the 4 bytes of a float or uint32, PCL's
// PointXYZRGB[A]) become uchar red, green, blue (and alpha for rgba), unless a field already
// takes one of those names or the field is not 4 bytes of COUNT 1 (then it is skipped). A
// repeated field name (other than `_`) is an error.
// Bodies:
//   ascii              one point per line, whitespace-separated, COUNT values per field (`_` and
//                      skipped fields included); blank lines are skipped; values keep their
//                      decimal text's double value whatever the declared type; a non-blank line
//                      after the last point is an error (POINTS would be wrong).
//   binary             POINTS records, row-major, little-endian, SIZE * COUNT bytes per field
//                      (`_` included); bytes after the last record are ignored.
//   binary_compressed  uint32 compressed size, uint32 uncompressed size, then an LZF stream
//                      (liblzf's format, decoded by liblzf with the sizes checked) holding each
//                      field's values for all points in turn (column-major); `_` fields take no
//                      bytes there, as in PCL's writer and reader. The uncompressed size must be
//                      POINTS * (sum of SIZE * COUNT over the non-`_` fields).
// NaN points: PCL stores organized clouds (HEIGHT > 1, from depth cameras) with NaN x/y/z for
// invalid pixels. They are not dropped silently: as for every other format, a non-finite
// coordinate is an error naming the point (0-based), and the message says how to clean such a
// cloud (PCL's removeNaNFromPointCloud). Dropping them would also break the promise that the
// output is in input order, point for point. NaN normals and scalars pass through.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <span>
#include <unordered_set>
#include <vector>

#include <lzf.h>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

// ---------------------------------------------------------------- helpers

template <typename T>
T load_le(const char* at) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), at, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(raw.begin(), raw.end());
  T value;
  std::memcpy(&value, raw.data(), sizeof(T));
  return value;
}

bool checked_mul(std::size_t a, std::size_t b, std::size_t& product) {
  if (a != 0 && b > std::numeric_limits<std::size_t>::max() / a) return false;
  product = a * b;
  return true;
}

bool checked_add(std::size_t a, std::size_t b, std::size_t& sum) {
  if (b > std::numeric_limits<std::size_t>::max() - a) return false;
  sum = a + b;
  return true;
}

/// The whole of `token` as an unsigned integer.
bool parse_size(std::string_view token, std::size_t& value) {
  std::uint64_t parsed = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), parsed);
  if (error != std::errc() || end != token.data() + token.size() || token.empty()) return false;
  if (parsed > std::numeric_limits<std::size_t>::max()) return false;
  value = static_cast<std::size_t>(parsed);
  return true;
}

bool is_blank_line(std::string_view line) {
  return std::all_of(line.begin(), line.end(), is_blank);
}

// ---------------------------------------------------------------- LZF

// Each LZF item yields at most 264 bytes (a back-reference of length 7 + 255 + 2) from 3 input
// bytes; a larger declared ratio is corrupt, and is refused before allocating the output.
constexpr std::size_t kMaxLzfRatio = 88;

/// Decodes liblzf's format with liblzf itself into exactly out.size() bytes. Returns what is
/// wrong with the stream, or "" when it decoded. liblzf checks every read against the input's
/// end and every write against the output's (CHECK_INPUT, Debian's default build); the sizes
/// around it are checked by the caller.
std::string lzf_decode(std::string_view in, std::span<char> out) {
  errno = 0;
  const unsigned decoded = lzf_decompress(in.data(), static_cast<unsigned>(in.size()), out.data(),
                                          static_cast<unsigned>(out.size()));
  if (decoded == 0 && errno == E2BIG) {
    return fmt::format("it expands past the uncompressed size {}", out.size());
  }
  if (decoded == 0 && errno == EINVAL) {
    return "corrupt data (a back-reference before the start of the output, or a run past the "
           "end of the stream)";
  }
  if (decoded != out.size()) {
    return fmt::format("stream ends after {} of {} uncompressed bytes", decoded, out.size());
  }
  return {};
}

// ---------------------------------------------------------------- header

enum class Encoding : std::uint8_t { Ascii, Binary, BinaryCompressed };

enum class Role : std::uint8_t { X, Y, Z, NormalX, NormalY, NormalZ, Scalar, Colour, Skipped };

enum class ValueKind : std::uint8_t { I8, I16, I32, I64, U8, U16, U32, U64, F32, F64 };

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  ValueKind kind = ValueKind::F32;
  Role role = Role::Skipped;
  std::size_t scalar = 0;       // index in cloud.scalars, for Role::Scalar (red, for Colour)
  std::size_t offset = 0;       // byte offset in a binary record
  std::size_t column = 0;       // byte offset of its column in binary_compressed data
  std::size_t first_value = 0;  // index of its first value on an ascii line
};

double decode(const char* at, ValueKind kind) {
  switch (kind) {
    case ValueKind::I8:
      return load_le<std::int8_t>(at);
    case ValueKind::I16:
      return load_le<std::int16_t>(at);
    case ValueKind::I32:
      return load_le<std::int32_t>(at);
    case ValueKind::I64:
      return static_cast<double>(load_le<std::int64_t>(at));
    case ValueKind::U8:
      return load_le<std::uint8_t>(at);
    case ValueKind::U16:
      return load_le<std::uint16_t>(at);
    case ValueKind::U32:
      return load_le<std::uint32_t>(at);
    case ValueKind::U64:
      return static_cast<double>(load_le<std::uint64_t>(at));
    case ValueKind::F32:
      return load_le<float>(at);
    case ValueKind::F64:
      return load_le<double>(at);
  }
  return 0.0;
}

// Packed colours: PCL's rgb (its PointXYZRGB, alpha in the top byte, ignored) and rgba, unpacked
// into uchar channels as PCL's own PLY writer does.
constexpr std::array<std::string_view, 4> kChannels = {"red", "green", "blue", "alpha"};
constexpr std::array<unsigned, 4> kChannelShift = {16, 8, 0, 24};

std::size_t channels(const PcdField& field) {
  return field.name == "rgba" ? 4 : 3;
}

/// The bits of a packed colour on an ascii line: PCL writes them as the uint32 (an rgb float's
/// bits may be a NaN); older writers wrote the float itself ("2.3509886e-38").
bool parse_packed_colour(std::string_view token, const PcdField& field, double& value) {
  std::uint32_t bits = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), bits);
  if (error == std::errc() && end == token.data() + token.size()) {
    value = bits;
    return true;
  }
  std::int32_t signed_bits = 0;  // TYPE I: the same bits, written signed
  const auto [signed_end, signed_error] =
      std::from_chars(token.data(), token.data() + token.size(), signed_bits);
  if (signed_error == std::errc() && signed_end == token.data() + token.size()) {
    value = static_cast<std::uint32_t>(signed_bits);
    return true;
  }
  if (field.type != 'F' || !parse_double(token, value)) return false;
  value = std::bit_cast<std::uint32_t>(static_cast<float>(value));
  return true;
}

/// One header keyword's line: the values after the keyword, and its line number (0: absent).
struct HeaderLine {
  std::vector<std::string_view> values;
  std::size_t line = 0;
  bool present() const { return line != 0; }
};

struct RawHeader {
  HeaderLine version, fields, size, type, count, width, height, viewpoint, points, data;
};

struct Keyword {
  std::string_view name;  // as written in error messages
  std::string_view lower;
  HeaderLine RawHeader::*entry;
};

constexpr std::array<Keyword, 11> kKeywords = {{
    {"VERSION", "version", &RawHeader::version},
    {"FIELDS", "fields", &RawHeader::fields},
    {"FIELDS", "columns", &RawHeader::fields},  // PCD .5
    {"SIZE", "size", &RawHeader::size},
    {"TYPE", "type", &RawHeader::type},
    {"COUNT", "count", &RawHeader::count},
    {"WIDTH", "width", &RawHeader::width},
    {"HEIGHT", "height", &RawHeader::height},
    {"VIEWPOINT", "viewpoint", &RawHeader::viewpoint},
    {"POINTS", "points", &RawHeader::points},
    {"DATA", "data", &RawHeader::data},
}};

/// The type a scalar keeps in memory and in the outputs: its own, but 8-byte integers, which
/// become float64 (as LAS's do; exact to 2^53).
ScalarType type_of(ValueKind kind) {
  constexpr std::array<ScalarType, 10> kTypes = {
      ScalarType::int8,    ScalarType::int16,  ScalarType::int32,  ScalarType::float64,
      ScalarType::uint8,   ScalarType::uint16, ScalarType::uint32, ScalarType::float64,
      ScalarType::float32, ScalarType::float64};
  return kTypes[static_cast<std::size_t>(kind)];
}

class PcdReader {
 public:
  PcdReader(const std::filesystem::path& path, std::string_view bytes)
      : path_(path), bytes_(bytes) {}

  PointCloud read() {
    read_header_lines();
    const bool v07 = read_version();
    read_encoding();
    read_fields(v07);
    read_dimensions();
    PointCloud cloud;
    for (const PcdField& field : fields_) {
      if (field.role == Role::Scalar) {
        cloud.scalars.push_back({field.name, {}, type_of(field.kind)});
      } else if (field.role == Role::Colour) {
        for (std::size_t c = 0; c < channels(field); ++c) {
          cloud.scalars.push_back({std::string(kChannels[c]), {}, ScalarType::uint8});
        }
      }
    }
    switch (encoding_) {
      case Encoding::Ascii:
        read_ascii(cloud);
        break;
      case Encoding::Binary:
        read_binary(cloud);
        break;
      case Encoding::BinaryCompressed:
        read_compressed(cloud);
        break;
    }
    check_finite(cloud);
    return cloud;
  }

 private:
  [[noreturn]] void fail_line(std::size_t line, const std::string& message) const {
    fail(path_, fmt::format("line {}: {}", line, message));
  }

  // ---- header lines

  void read_header_lines() {
    LineCursor lines(bytes_);
    std::string_view line;
    std::vector<std::string_view> tokens;
    while (lines.next(line)) {
      split_blanks(line, tokens);
      if (tokens.empty() || tokens[0].starts_with('#')) continue;
      const std::string lower = to_lower(tokens[0]);
      const auto keyword = std::find_if(kKeywords.begin(), kKeywords.end(),
                                        [&](const Keyword& k) { return k.lower == lower; });
      if (keyword == kKeywords.end()) {
        fail_line(lines.line_number(), fmt::format("unknown header keyword {} (not a PCD header?)",
                                                   quote_token(tokens[0])));
      }
      HeaderLine& entry = raw_.*(keyword->entry);
      if (entry.present()) {
        fail_line(lines.line_number(),
                  fmt::format("repeated {} (first on line {})", keyword->name, entry.line));
      }
      entry.values.assign(tokens.begin() + 1, tokens.end());
      entry.line = lines.line_number();
      if (&entry == &raw_.data) {
        body_start_ = lines.offset();
        body_lines_before_ = lines.line_number();
        return;
      }
    }
    fail(path_, "missing DATA line (the PCD header never ends)");
  }

  const HeaderLine& require(const HeaderLine& entry, std::string_view name) const {
    if (!entry.present()) fail(path_, fmt::format("missing {} line in the PCD header", name));
    return entry;
  }

  std::string_view single_value(const HeaderLine& entry, std::string_view name) const {
    if (entry.values.size() != 1) {
      fail_line(entry.line, fmt::format("{} takes one value, found {}", name, entry.values.size()));
    }
    return entry.values[0];
  }

  std::size_t size_value(const HeaderLine& entry, std::string_view name) const {
    const std::string_view token = single_value(entry, name);
    std::size_t value = 0;
    if (!parse_size(token, value)) {
      fail_line(entry.line, fmt::format("bad {} value {}", name, quote_token(token)));
    }
    return value;
  }

  /// True for VERSION 0.7 (or none given: false, an older header).
  bool read_version() const {
    if (!raw_.version.present()) return false;
    const std::string_view token = single_value(raw_.version, "VERSION");
    double version = 0.0;
    if (!parse_double(token, version) || version < 0.45 || version > 0.75) {
      fail_line(raw_.version.line,
                fmt::format("unsupported VERSION {} (PCD 0.5-0.7 are read)", quote_token(token)));
    }
    return version > 0.65;
  }

  void read_encoding() {
    const std::string_view token = single_value(raw_.data, "DATA");
    const std::string lower = to_lower(token);
    if (lower == "ascii") {
      encoding_ = Encoding::Ascii;
    } else if (lower == "binary") {
      encoding_ = Encoding::Binary;
    } else if (lower == "binary_compressed") {
      encoding_ = Encoding::BinaryCompressed;
    } else {
      fail_line(raw_.data.line, fmt::format("unsupported DATA {} (ascii, binary or "
                                            "binary_compressed)",
                                            quote_token(token)));
    }
  }

  // ---- fields

  /// `entry` must have one value per field.
  void check_per_field(const HeaderLine& entry, std::string_view name) const {
    if (entry.values.size() != fields_.size()) {
      fail_line(entry.line, fmt::format("{} has {} values but FIELDS has {}", name,
                                        entry.values.size(), fields_.size()));
    }
  }

  std::size_t field_number(const HeaderLine& entry, std::string_view name, std::size_t i) const {
    std::size_t value = 0;
    if (!parse_size(entry.values[i], value) || value == 0) {
      fail_line(entry.line,
                fmt::format("bad {} {} for field {}", name, quote_token(entry.values[i]),
                            quote_token(fields_[i].name)));
    }
    return value;
  }

  void read_types(bool v07) {
    const bool typed = v07 || raw_.size.present() || raw_.type.present();
    if (!typed) return;  // pre-0.7 header without SIZE and TYPE: every field is F4
    require(raw_.size, "SIZE");
    require(raw_.type, "TYPE");
    check_per_field(raw_.size, "SIZE");
    check_per_field(raw_.type, "TYPE");
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      PcdField& field = fields_[i];
      field.size = field_number(raw_.size, "SIZE", i);
      const std::string_view type = raw_.type.values[i];
      const char letter = type.size() == 1 ? to_lower(type)[0] : '?';
      if (letter != 'i' && letter != 'u' && letter != 'f') {
        fail_line(raw_.type.line, fmt::format("unknown TYPE {} for field {} (I, U or F)",
                                              quote_token(type), quote_token(field.name)));
      }
      field.type = static_cast<char>(letter - 'a' + 'A');
    }
  }

  void set_kind(PcdField& field) const {
    constexpr std::array<ValueKind, 4> kSigned = {ValueKind::I8, ValueKind::I16, ValueKind::I32,
                                                  ValueKind::I64};
    constexpr std::array<ValueKind, 4> kUnsigned = {ValueKind::U8, ValueKind::U16, ValueKind::U32,
                                                    ValueKind::U64};
    const std::size_t s = field.size;
    const int log2 = s == 1 ? 0 : s == 2 ? 1 : s == 4 ? 2 : s == 8 ? 3 : -1;
    bool ok = log2 >= 0;
    if (ok && field.type == 'I') {
      field.kind = kSigned[static_cast<std::size_t>(log2)];
    } else if (ok && field.type == 'U') {
      field.kind = kUnsigned[static_cast<std::size_t>(log2)];
    } else if (ok && field.type == 'F' && (s == 4 || s == 8)) {
      field.kind = s == 4 ? ValueKind::F32 : ValueKind::F64;
    } else {
      ok = false;
    }
    if (!ok) {
      fail(path_, fmt::format("unsupported TYPE/SIZE {}{} for field {} (supported: I1 I2 I4 I8 "
                              "U1 U2 U4 U8 F4 F8)",
                              field.type, s, quote_token(field.name)));
    }
  }

  /// An rgb or rgba field of 4 bytes, COUNT 1, whose channel names no other field takes.
  bool is_packed_colour(const PcdField& field) const {
    if ((field.name != "rgb" && field.name != "rgba") || field.size != 4 || field.count != 1) {
      return false;
    }
    return std::none_of(fields_.begin(), fields_.end(), [&](const PcdField& other) {
      return std::find(kChannels.begin(), kChannels.end(), other.name) != kChannels.end();
    });
  }

  void assign_roles() {
    static constexpr std::array<std::string_view, 6> kNamed = {"x",        "y",        "z",
                                                               "normal_x", "normal_y", "normal_z"};
    std::array<int, 6> found = {-1, -1, -1, -1, -1, -1};
    bool colour_taken = false;
    std::unordered_set<std::string_view> seen;  // not a scan of the earlier names: quadratic
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      PcdField& field = fields_[i];
      if (field.name == "_") continue;  // padding, may repeat
      if (!seen.insert(field.name).second) {
        fail_line(raw_.fields.line, fmt::format("repeated field {}", quote_token(field.name)));
      }
      if (field.name == "rgb" || field.name == "rgba") {
        // The first of rgb and rgba only: both would give red, green and blue twice.
        if (!colour_taken && is_packed_colour(field)) {
          colour_taken = true;
          field.role = Role::Colour;
          field.kind = ValueKind::U32;  // its bits, whatever TYPE says
        }
        continue;  // else skipped: its bits are no number
      }
      const auto named = std::find(kNamed.begin(), kNamed.end(), field.name);
      if (named != kNamed.end() && named - kNamed.begin() < 3 && field.count != 1) {
        fail_line(raw_.count.line, fmt::format("field {} has COUNT {} (x, y and z must be single "
                                               "values)",
                                               field.name, field.count));
      }
      if (field.count != 1) continue;  // histograms and other arrays
      if (named == kNamed.end()) {
        field.role = Role::Scalar;
      } else {
        const auto index = static_cast<std::size_t>(named - kNamed.begin());
        found[index] = static_cast<int>(i);
        field.role = static_cast<Role>(index);
      }
    }
    for (std::size_t axis = 0; axis < 3; ++axis) {
      if (found[axis] < 0) {
        fail(path_, fmt::format("missing field '{}' (x, y and z are required)", kNamed[axis]));
      }
    }
    has_normals_ = found[3] >= 0 && found[4] >= 0 && found[5] >= 0;
    std::size_t scalars = 0;
    for (PcdField& field : fields_) {
      const bool normal =
          field.role == Role::NormalX || field.role == Role::NormalY || field.role == Role::NormalZ;
      if (normal && !has_normals_) field.role = Role::Scalar;
      if (field.role == Role::Scalar) field.scalar = scalars++;
      if (field.role == Role::Colour) {
        field.scalar = scalars;
        scalars += channels(field);
      }
    }
  }

  void compute_layout() {
    std::size_t offset = 0;
    std::size_t packed = 0;
    std::size_t values = 0;
    for (PcdField& field : fields_) {
      std::size_t bytes = 0;
      const bool ok = checked_mul(field.size, field.count, bytes) &&
                      checked_add(offset, bytes, offset) &&
                      checked_add(values, field.count, values) &&
                      (field.name == "_" || checked_add(packed, bytes, packed));
      if (!ok)
        fail(path_, fmt::format("COUNT {} of field {} is too large", field.count,
                                quote_token(field.name)));
      field.offset = offset - bytes;
      field.first_value = values - field.count;
    }
    record_size_ = offset;
    packed_size_ = packed;
    values_per_line_ = values;
  }

  void read_fields(bool v07) {
    const HeaderLine& names = require(raw_.fields, "FIELDS");
    if (names.values.empty()) fail_line(names.line, "FIELDS lists no fields");
    fields_.resize(names.values.size());
    for (std::size_t i = 0; i < fields_.size(); ++i) fields_[i].name = names.values[i];
    read_types(v07);
    if (raw_.count.present()) {
      check_per_field(raw_.count, "COUNT");
      for (std::size_t i = 0; i < fields_.size(); ++i) {
        fields_[i].count = field_number(raw_.count, "COUNT", i);
      }
    }
    for (PcdField& field : fields_) set_kind(field);
    assign_roles();
    compute_layout();
  }

  // ---- dimensions

  /// As PCL's readHeader, whatever the VERSION: without WIDTH and HEIGHT the cloud is
  /// unorganized (POINTS x 1), without HEIGHT it is one row; a HEIGHT needs its WIDTH.
  void read_dimensions() {
    points_ = size_value(require(raw_.points, "POINTS"), "POINTS");
    std::size_t width = points_;
    std::size_t height = 1;
    if (raw_.height.present()) {
      if (!raw_.width.present()) fail(path_, "HEIGHT without WIDTH in the PCD header");
      height = size_value(raw_.height, "HEIGHT");
    }
    if (raw_.width.present()) width = size_value(raw_.width, "WIDTH");
    std::size_t product = 0;
    if (!checked_mul(width, height, product) || product != points_) {
      fail(path_,
           fmt::format("POINTS {} does not match WIDTH {} x HEIGHT {}", points_, width, height));
    }
    if (points_ == 0) fail(path_, "contains no points");
  }

  // ---- bodies

  void reserve(PointCloud& cloud, std::size_t count) const {
    cloud.positions.reserve(count);
    if (has_normals_) cloud.normals.reserve(count);
    for (const PcdField& field : fields_) {
      const bool normal =
          field.role == Role::NormalX || field.role == Role::NormalY || field.role == Role::NormalZ;
      cloud.double_normals |= normal && type_of(field.kind) == ScalarType::float64;
    }
    for (ScalarField& scalar : cloud.scalars) scalar.values.reserve(count);
  }

  /// Stores one value of a kept field into the point being assembled.
  void store(PointCloud& cloud, const PcdField& field, double value, Eigen::Vector3d& position,
             Eigen::Vector3d& normal) const {
    switch (field.role) {
      case Role::X:
      case Role::Y:
      case Role::Z:
        position[static_cast<int>(field.role)] = value;
        break;
      case Role::NormalX:
      case Role::NormalY:
      case Role::NormalZ:
        normal[static_cast<int>(field.role) - 3] = value;
        break;
      case Role::Scalar:
        cloud.scalars[field.scalar].values.push_back(value);
        break;
      case Role::Colour: {
        const auto bits = static_cast<std::uint32_t>(value);
        for (std::size_t c = 0; c < channels(field); ++c) {
          cloud.scalars[field.scalar + c].values.push_back((bits >> kChannelShift[c]) & 0xFFu);
        }
        break;
      }
      case Role::Skipped:
        break;
    }
  }

  void push_point(PointCloud& cloud, const Eigen::Vector3d& position,
                  const Eigen::Vector3d& normal) const {
    cloud.positions.push_back(position);
    if (has_normals_) cloud.normals.push_back(normal);
  }

  void read_ascii(PointCloud& cloud) const {
    LineCursor lines(bytes_, body_start_, body_lines_before_);
    // Each point is at least a line of one value, 2 bytes (the last may lack its '\n'): a
    // POINTS the body cannot hold is refused before allocating. The lines themselves say what
    // is wrong with a body that holds fewer values.
    const std::size_t room = (lines.remaining() + 1) / 2;
    if (points_ > room) {
      fail(path_, fmt::format("truncated ascii body: POINTS is {}, the {} bytes after the header "
                              "hold at most {} points",
                              points_, lines.remaining(), room));
    }
    // Room for the points that the body's values can hold, 2 bytes each, at most: a reserve of
    // POINTS values for each of 2,000 fields had been 4,000 times the body.
    reserve(cloud, std::min(points_, room / std::max<std::size_t>(values_per_line_, 1)));
    std::vector<std::string_view> tokens;
    std::string_view line;
    std::size_t point = 0;
    while (point < points_ && lines.next(line)) {
      split_blanks(line, tokens);
      if (tokens.empty()) continue;
      if (tokens.size() != values_per_line_) {
        fail_line(lines.line_number(), fmt::format("point {}: expected {} values, found {}", point,
                                                   values_per_line_, tokens.size()));
      }
      Eigen::Vector3d position = Eigen::Vector3d::Zero();
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      for (const PcdField& field : fields_) {
        if (field.role == Role::Skipped) continue;
        const std::string_view token = tokens[field.first_value];
        double value = 0.0;
        if (!(field.role == Role::Colour ? parse_packed_colour(token, field, value)
                                         : parse_double(token, value))) {
          fail_line(lines.line_number(), fmt::format("point {}: non-number {} for field {}", point,
                                                     quote_token(token), quote_token(field.name)));
        }
        if (field.role != Role::Colour && !holds_value(type_of(field.kind), value)) {
          fail_line(lines.line_number(),
                    fmt::format("point {}: {} for field {} is no {}{} value", point, token,
                                quote_token(field.name), field.type, field.size));
        }
        store(cloud, field, value, position, normal);
      }
      push_point(cloud, position, normal);
      ++point;
    }
    if (point < points_) {
      fail(path_,
           fmt::format("truncated ascii body: POINTS is {}, found {} points", points_, point));
    }
    while (lines.next(line)) {
      if (!is_blank_line(line)) {
        fail_line(lines.line_number(),
                  fmt::format("data after the last of the {} points (POINTS)", points_));
      }
    }
  }

  /// Reads every point from binary data; `locate(point, field)` gives the field's bytes.
  template <typename Locate>
  void read_records(PointCloud& cloud, Locate locate) const {
    reserve(cloud, points_);
    for (std::size_t point = 0; point < points_; ++point) {
      Eigen::Vector3d position = Eigen::Vector3d::Zero();
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      for (const PcdField& field : fields_) {
        if (field.role == Role::Skipped) continue;
        store(cloud, field, decode(locate(point, field), field.kind), position, normal);
      }
      push_point(cloud, position, normal);
    }
  }

  void read_binary(PointCloud& cloud) const {
    const std::string_view body = bytes_.substr(body_start_);
    std::size_t needed = 0;
    if (!checked_mul(points_, record_size_, needed) || body.size() < needed) {
      fail(path_, fmt::format("truncated binary body at point {}: {} points of {} bytes, {} bytes "
                              "present",
                              body.size() / record_size_, points_, record_size_, body.size()));
    }
    read_records(cloud, [&](std::size_t point, const PcdField& field) {
      return body.data() + point * record_size_ + field.offset;
    });
  }

  void read_compressed(PointCloud& cloud) {
    const std::string_view body = bytes_.substr(body_start_);
    if (body.size() < 8) {
      fail(path_, "truncated binary_compressed body: no compressed/uncompressed size");
    }
    const std::size_t compressed = load_le<std::uint32_t>(body.data());
    const std::size_t uncompressed = load_le<std::uint32_t>(body.data() + 4);
    std::size_t expected = 0;
    if (!checked_mul(points_, packed_size_, expected) || uncompressed != expected) {
      fail(path_, fmt::format("binary_compressed uncompressed size {} does not match {} points "
                              "of {} bytes",
                              uncompressed, points_, packed_size_));
    }
    if (compressed > body.size() - 8) {
      fail(path_, fmt::format("truncated binary_compressed body: compressed size {}, {} bytes "
                              "present",
                              compressed, body.size() - 8));
    }
    if (uncompressed / kMaxLzfRatio > compressed) {
      fail(path_, fmt::format("bad LZF stream: {} compressed bytes cannot expand to {}", compressed,
                              uncompressed));
    }
    // Not zeroed: a corrupt stream fails early, having touched only the pages it wrote (88
    // times the file, zero-filled, had been resident before the decoder looked at a byte).
    const std::unique_ptr<char[]> data(new char[uncompressed]);
    const std::string problem =
        lzf_decode(body.substr(8, compressed), std::span<char>(data.get(), uncompressed));
    if (!problem.empty()) fail(path_, "bad LZF stream: " + problem);
    std::size_t column = 0;
    for (PcdField& field : fields_) {
      if (field.name == "_") continue;
      field.column = column;
      column += points_ * field.size * field.count;  // bounded by `expected`
    }
    read_records(cloud, [&](std::size_t point, const PcdField& field) {
      return data.get() + field.column + point * field.size;  // kept fields have COUNT 1
    });
  }

  void check_finite(const PointCloud& cloud) const {
    for (std::size_t i = 0; i < cloud.positions.size(); ++i) {
      if (!cloud.positions[i].allFinite()) {
        fail(path_, fmt::format("non-finite coordinate at point {} (organized PCD clouds with NaN "
                                "pixels: remove them first, e.g. with PCL's "
                                "removeNaNFromPointCloud)",
                                i));
      }
    }
  }

  const std::filesystem::path& path_;
  std::string_view bytes_;
  RawHeader raw_;
  std::size_t body_start_ = 0;
  std::size_t body_lines_before_ = 0;
  Encoding encoding_ = Encoding::Ascii;
  std::vector<PcdField> fields_;
  bool has_normals_ = false;
  std::size_t record_size_ = 0;      // binary record: every field, `_` included
  std::size_t packed_size_ = 0;      // binary_compressed per point: `_` excluded
  std::size_t values_per_line_ = 0;  // ascii values per point
  std::size_t points_ = 0;
};

}  // namespace

PointCloud read_pcd_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  return PcdReader(path, bytes).read();
}

}  // namespace vbnoise::io::detail
