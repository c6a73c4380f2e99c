// Text point sets (.xyz .txt .csv .pts .pwn .asc): one point per line, "x y z" or
// "x y z nx ny nz", values separated by blanks, commas and/or semicolons (runs of separators count
// as one). Decimal commas, as spreadsheets write them in much of Europe, are read too: the first
// non-comment line that holds a comma decides, once for the file, that commas are decimal points
// when that line also holds a semicolon ("1,5;2;3,25") or when its blank-separated values each
// hold at most one comma, always between digits, and the line no '.' ("1,5\t2\t3,25").
// Blank lines and lines whose first non-blank characters are '#' or '//' are comments. The first
// non-comment line is skipped when none of its values is a number (a CSV header "x,y,z").
// A header that names x, y and z columns (that line, or a "//" comment just before the data, as
// CloudCompare writes "//X,Y,Z,R,G,B") says what each column is, in any order and number:
// x y z, nx ny nz (the normals, all three), r g b or red green blue (uchar colours), and any
// other name a float64 scalar of that name. Every data line must have the column count of the
// first one (or of the header); anything else is an error naming the line. Open3D's text formats,
// as Open3D writes them: .xyzn (x y z nx ny nz), .xyzrgb (x y z r g b, colours in [0, 1], kept as
// uchar red green blue like Open3D's PLY writer) and .pts (a first line with the point count,
// checked; then x y z, x y z i, or x y z i r g b with uchar colours, as Leica PTS; 6 values are x y
// z nx ny nz as before). A .pts of several scans, as Leica Cyclone exports them, has a count line
// before each scan; the scans are read one after another.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <vector>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

/// Whether commas separate values or are decimal points (decided once per file).
enum class Commas { undecided, separate, decimal };

bool is_separator(char c, Commas commas) {
  return is_blank(c) || c == ';' || (c == ',' && commas != Commas::decimal);
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

/// How the commas of `line` read (see the file comment); undecided when it holds none.
Commas commas_of(std::string_view line) {
  if (line.find(',') == std::string_view::npos) return Commas::undecided;
  if (line.find(';') != std::string_view::npos) return Commas::decimal;
  if (line.find('.') != std::string_view::npos) return Commas::separate;
  std::vector<std::string_view> values;
  split_blanks(line, values);
  if (values.size() < 2) return Commas::separate;  // "1,2,3"
  for (std::string_view value : values) {
    const std::size_t at = value.find(',');
    if (at == std::string_view::npos) continue;
    const bool between_digits =
        at > 0 && at + 1 < value.size() && is_digit(value[at - 1]) && is_digit(value[at + 1]);
    if (!between_digits || value.find(',', at + 1) != std::string_view::npos) {
      return Commas::separate;  // "1, 2, 3" or "1,2 3,4,5"
    }
  }
  return Commas::decimal;
}

/// parse_double, with a decimal comma read as a point.
bool parse_value(std::string_view token, Commas commas, double& value) {
  if (commas != Commas::decimal || token.find(',') == std::string_view::npos) {
    return parse_double(token, value);
  }
  std::string dotted(token);
  std::replace(dotted.begin(), dotted.end(), ',', '.');
  return parse_double(dotted, value);
}

bool is_comment_or_blank(std::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && is_blank(line[i])) ++i;
  const std::string_view rest = line.substr(i);
  return rest.empty() || rest.starts_with('#') || rest.starts_with("//");
}

void split_fields(std::string_view line, Commas commas, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_separator(line[i], commas)) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_separator(line[i], commas)) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
}

/// What the columns of a text file mean, by its extension.
enum class TextLayout {
  generic,  // x y z [nx ny nz]
  xyzn,     // x y z nx ny nz
  xyzrgb,   // x y z r g b, r g b in [0, 1]
  pts,      // count line; x y z [i] | x y z nx ny nz | x y z i r g b
};

TextLayout layout_of(const std::filesystem::path& path) {
  const std::string extension = to_lower(path.extension().string());
  if (extension == ".xyzn") return TextLayout::xyzn;
  if (extension == ".xyzrgb") return TextLayout::xyzrgb;
  if (extension == ".pts") return TextLayout::pts;
  return TextLayout::generic;
}

/// The column counts a layout accepts, for the error message too.
std::vector<std::size_t> allowed_columns(TextLayout layout) {
  switch (layout) {
    case TextLayout::xyzn:
    case TextLayout::xyzrgb:
      return {6};
    case TextLayout::pts:
      return {3, 4, 6, 7};
    case TextLayout::generic:
      break;
  }
  return {3, 6};
}

std::string_view columns_text(TextLayout layout) {
  switch (layout) {
    case TextLayout::xyzn:
      return "6 values (x y z nx ny nz)";
    case TextLayout::xyzrgb:
      return "6 values (x y z r g b)";
    case TextLayout::pts:
      return "3, 4, 6 or 7 values (x y z [i] [r g b] | x y z nx ny nz)";
    case TextLayout::generic:
      break;
  }
  return "3 or 6 values (x y z [nx ny nz])";
}

/// A .pts count line: one non-negative integer alone.
bool is_count_line(const std::vector<std::string_view>& fields, std::size_t& count) {
  if (fields.size() != 1) return false;
  const auto [end, error] =
      std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), count);
  return error == std::errc() && end == fields[0].data() + fields[0].size();
}

/// What a named column holds.
struct NamedColumn {
  enum class Kind { position, normal, colour, scalar } kind;
  std::size_t index;  // the axis (position, normal), colour channel, or scalar
};

/// A header's name, as compared: lower case, without quotes.
std::string column_name(std::string_view field) {
  std::string name = to_lower(field);
  std::erase(name, '"');
  std::erase(name, '\'');
  return name;
}

int axis_of(const std::string& name, const std::array<const char*, 3>& names) {
  for (int axis = 0; axis < 3; ++axis) {
    if (name == names[axis]) return axis;
  }
  return -1;
}

bool none_numeric(const std::vector<std::string_view>& fields, Commas commas) {
  double ignored;
  for (std::string_view field : fields) {
    if (parse_value(field, commas, ignored)) return false;
  }
  return true;
}

class TextReader {
 public:
  TextReader(const std::filesystem::path& path, std::string_view bytes)
      : path_(path), lines_(bytes), layout_(layout_of(path)) {}

  PointCloud read() {
    std::string_view line;
    bool first_data_line = true;
    std::vector<std::string> comment_header;  // the last "//" comment before the data
    while (lines_.next(line)) {
      if (is_comment_or_blank(line)) {
        if (first_data_line) remember_comment_header(line, comment_header);
        continue;
      }
      if (commas_ == Commas::undecided) commas_ = commas_of(line);
      split_fields(line, commas_, fields_);
      if (fields_.empty()) continue;  // a line of commas only
      if (first_data_line) {
        first_data_line = false;
        if (none_numeric(fields_, commas_)) {  // CSV header
          take_header({fields_.begin(), fields_.end()});
          continue;
        }
        if (comment_header.size() == fields_.size()) take_header(comment_header);
      }
      // A count line starts a .pts, and each further scan of one that starts with it.
      std::size_t count = 0;
      if (layout_ == TextLayout::pts && (has_count_ || cloud_.positions.empty()) &&
          is_count_line(fields_, count)) {
        start_scan(count);
        continue;
      }
      add_point();
    }
    if (cloud_.positions.empty()) fail(path_, "contains no points");
    end_scan();
    move_columns();
    return std::move(cloud_);
  }

 private:
  [[noreturn]] void fail_line(const std::string& message) const {
    fail(path_, fmt::format("line {}: {}", lines_.line_number(), message));
  }

  /// A .pts count line: the scan before it must hold what its own count line declared.
  void start_scan(std::size_t count) {
    end_scan();
    has_count_ = true;
    declared_ = count;
    scan_start_ = cloud_.positions.size();
    count_line_ = lines_.line_number();
  }

  void end_scan() const {
    const std::size_t held = cloud_.positions.size() - scan_start_;
    if (!has_count_ || held == declared_) return;
    fail(path_, fmt::format("line {}: the count line declares {} points, its scan holds {}",
                            count_line_, declared_, held));
  }

  /// A "//" comment whose fields are all names: a header, if the data's first line agrees.
  static void remember_comment_header(std::string_view line, std::vector<std::string>& header) {
    const std::size_t at = line.find("//");
    if (at == std::string_view::npos) return;
    std::vector<std::string_view> fields;
    split_fields(line.substr(at + 2), Commas::undecided, fields);
    if (fields.empty() || !none_numeric(fields, Commas::undecided)) return;
    header.assign(fields.begin(), fields.end());
  }

  /// Maps the columns by a header's names, when it names x, y and z; else the header is only
  /// skipped, as before.
  void take_header(const std::vector<std::string>& fields) {
    if (layout_ != TextLayout::generic) return;
    std::vector<std::string> names;
    for (const std::string& field : fields) names.push_back(column_name(field));
    constexpr std::array<const char*, 3> kPosition = {"x", "y", "z"};
    constexpr std::array<const char*, 3> kNormal = {"nx", "ny", "nz"};
    constexpr std::array<const char*, 3> kShort = {"r", "g", "b"};
    constexpr std::array<const char*, 3> kColour = {"red", "green", "blue"};
    const auto count = [&](const std::array<const char*, 3>& set) {
      int found = 0;
      for (const std::string& name : names) found += axis_of(name, set) >= 0 ? 1 : 0;
      return found;
    };
    for (const char* axis : kPosition) {
      if (std::find(names.begin(), names.end(), axis) == names.end()) return;  // no x, y or z
    }
    for (std::size_t c = 0; c < names.size(); ++c) {
      for (std::size_t d = 0; d < c; ++d) {
        if (names[d] == names[c]) {
          fail_line(fmt::format("the header names the column {} twice", quote_token(fields[c])));
        }
      }
    }
    const bool normals = count(kNormal) == 3;
    const bool colours = count(kShort) == 3 || count(kColour) == 3;
    for (std::size_t c = 0; c < names.size(); ++c) {
      const std::string& name = names[c];
      int axis = axis_of(name, kPosition);
      if (axis >= 0) {
        named_.push_back({NamedColumn::Kind::position, std::size_t(axis)});
      } else if (normals && (axis = axis_of(name, kNormal)) >= 0) {
        named_.push_back({NamedColumn::Kind::normal, std::size_t(axis)});
      } else if (colours && (axis = std::max(axis_of(name, kShort), axis_of(name, kColour))) >= 0) {
        named_.push_back({NamedColumn::Kind::colour, std::size_t(axis)});
      } else {
        named_.push_back({NamedColumn::Kind::scalar, named_scalars_.size()});
        named_scalars_.push_back({name, {}, ScalarType::float64});
      }
    }
    columns_ = names.size();
    columns_line_ = lines_.line_number();
  }

  /// A data line of a file whose header named its columns.
  void add_named_point() {
    Eigen::Vector3d position, normal;
    std::array<double, 3> colour{};
    bool coloured = false;
    for (std::size_t c = 0; c < columns_; ++c) {
      double value = 0.0;
      if (!parse_value(fields_[c], commas_, value)) {
        fail_line(fmt::format("non-number {}", quote_token(fields_[c])));
      }
      const NamedColumn& column = named_[c];
      switch (column.kind) {
        case NamedColumn::Kind::position:
          position[column.index] = value;
          break;
        case NamedColumn::Kind::normal:
          normal[column.index] = value;
          break;
        case NamedColumn::Kind::colour:
          colour[column.index] = value;
          coloured = true;
          break;
        case NamedColumn::Kind::scalar:
          named_scalars_[column.index].values.push_back(value);
          break;
      }
    }
    if (!position.allFinite()) fail_line("non-finite coordinate");
    cloud_.positions.push_back(position);
    if (std::any_of(named_.begin(), named_.end(),
                    [](const NamedColumn& c) { return c.kind == NamedColumn::Kind::normal; })) {
      cloud_.normals.push_back(normal);
    }
    for (int c = 0; c < 3 && coloured; ++c) colours_[c].push_back(colour[c]);
  }

  void check_column_count() {
    if (columns_ == 0) {
      const std::vector<std::size_t> allowed = allowed_columns(layout_);
      if (std::find(allowed.begin(), allowed.end(), fields_.size()) == allowed.end()) {
        fail_line(fmt::format("expected {}, found {}", columns_text(layout_), fields_.size()));
      }
      columns_ = fields_.size();
      columns_line_ = lines_.line_number();
    } else if (fields_.size() != columns_) {
      fail_line(fmt::format("expected {} values as on line {}, found {}", columns_, columns_line_,
                            fields_.size()));
    }
  }

  void add_point() {
    check_column_count();
    if (!named_.empty()) return add_named_point();
    std::array<double, 7> values{};
    for (std::size_t i = 0; i < columns_; ++i) {
      if (!parse_value(fields_[i], commas_, values[i])) {
        fail_line(fmt::format("non-number {}", quote_token(fields_[i])));
      }
    }
    const Eigen::Vector3d position(values[0], values[1], values[2]);
    if (!position.allFinite()) fail_line("non-finite coordinate");
    cloud_.positions.push_back(position);
    if (columns_ == 6 && layout_ != TextLayout::xyzrgb) {
      cloud_.normals.emplace_back(values[3], values[4], values[5]);
    } else if (columns_ == 6) {  // Open3D's colours in [0, 1], as uchar like its PLY writer
      for (int c = 0; c < 3; ++c) colours_[c].push_back(std::round(255.0 * values[3 + c]));
    } else if (columns_ >= 4) {  // .pts: intensity, then uchar colours
      intensity_.push_back(values[3]);
      for (int c = 0; c < 3 && columns_ == 7; ++c) colours_[c].push_back(values[4 + c]);
    }
  }

  /// The intensity and colour columns become scalar fields, then the named ones.
  void move_columns() {
    if (!intensity_.empty()) {
      cloud_.scalars.push_back({"intensity", std::move(intensity_), ScalarType::float32});
    }
    constexpr std::array<const char*, 3> kNames = {"red", "green", "blue"};
    // Colours are uchar, as Leica's and CloudCompare's 0-255; named colours of other values
    // (in [0, 1]) stay as they are, float32.
    const auto uchar = [](const std::vector<double>& values) {
      return std::all_of(values.begin(), values.end(),
                         [](double v) { return v >= 0.0 && v <= 255.0 && v == std::floor(v); });
    };
    const bool bytes = uchar(colours_[0]) && uchar(colours_[1]) && uchar(colours_[2]);
    for (int c = 0; c < 3; ++c) {
      if (colours_[c].empty()) continue;
      cloud_.scalars.push_back({kNames[c], std::move(colours_[c]),
                                bytes || named_.empty() ? ScalarType::uint8 : ScalarType::float32});
    }
    for (ScalarField& field : named_scalars_) cloud_.scalars.push_back(std::move(field));
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  std::vector<std::string_view> fields_;
  std::size_t columns_ = 0;
  std::size_t columns_line_ = 0;
  TextLayout layout_;
  Commas commas_ = Commas::undecided;
  bool has_count_ = false;      // a .pts count line was read
  std::size_t declared_ = 0;    // the count the last one declares
  std::size_t scan_start_ = 0;  // the index of its scan's first point
  std::size_t count_line_ = 0;  // its line number
  std::vector<double> intensity_;
  std::array<std::vector<double>, 3> colours_;
  std::vector<NamedColumn> named_;          // by the header's names, or empty
  std::vector<ScalarField> named_scalars_;  // the named columns that are no x y z, normal, colour
  PointCloud cloud_;
};

}  // namespace

PointCloud read_text_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  // The byte order mark that Windows tools put first: "non-number '\xef\xbb\xbf0.0'" otherwise.
  if (bytes.starts_with("\xEF\xBB\xBF")) bytes.remove_prefix(3);
  return TextReader(path, bytes).read();
}

}  // namespace vbnoise::io::detail
