// Text point sets (.xyz .txt .csv .pts .pwn .asc): one point per line, "x y z" or
// "x y z nx ny nz". Blank lines and lines whose first non-blank characters are '#' or '//' are
// comments; a UTF-8 byte order mark is skipped, UTF-16 is refused.
//
// Separators (src/io/text_fields.hpp), named by a first line "sep=;" (",", or a tab) as Excel
// writes it, else decided once for the file by its first data line that holds a ';' or a ',':
// - a ';' makes ';' the only separator, blanks around values trimmed, and ',' a decimal point
//   (a spreadsheet's CSV in much of Europe: "1,5;2;3,25");
// - else commas are decimal points when every comma lies between two digits, no blank-separated
//   value holds two, there are at least two such values and no '.' ("1,5<TAB>2<TAB>3,25");
// - else blanks and commas separate (runs count as one). A value that holds a '.' and a comma
//   between digits ("1.234,56<TAB>7") is an error: thousands grouping is not read.
//
// Headers: the first non-comment line is a header when none of its values is a number (a CSV
// header "x,y,z"); else the last "//" or "#" comment before the first point (CloudCompare's
// "//X,Y,Z,R,G,B", numpy's "# x y z r g b") that has as many names as the data has values, none a
// number. A header is split as the first data line is (so that "Gps Time" is one name); names are
// lower-cased and unquoted, inner blanks made '_'. A header that names x, y and z (or the normals
// or colours and every column: then the first three columns are x y z) says what each column is:
// nx ny nz (or normalx ..., normal_x ...) the normals, r g b or red green blue colours (uchar
// when 0-255 integers), any other name a float64 scalar of that name. Every data line must have
// the column count of the first one (or of the header); anything else is an error naming the line.
// The caller's column names (ReadOptions::columns) take the header's place, for a file with none
// (x y z intensity, x y z r g b nx ny nz: ambiguous by their count) or in place of its own.
//
// A first data line holding one integer alone is the point count, checked. Open3D's text
// formats, as Open3D writes them: .xyzn (x y z nx ny nz), .xyzrgb (x y z r g b, colours in
// [0, 1], kept as uchar red green blue like Open3D's PLY writer) and .pts (x y z, x y z i, or
// x y z i r g b with uchar colours, as Leica PTS; 6 values as in any other text file). Six
// values without a header (.xyzn and .xyzrgb aside) are x y z r g b when the last three are 0-255
// integers, some above 1, as CloudCompare writes colours; else x y z nx ny nz. A .pts
// of several scans, as Leica Cyclone exports them, has a count line before each scan; the scans
// are read one after another.
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <unordered_set>
#include <vector>

#include "formats.hpp"
#include "text_fields.hpp"

namespace vbnoise::io::detail {
namespace {

bool is_comment_or_blank(std::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && is_blank(line[i])) ++i;
  const std::string_view rest = line.substr(i);
  return rest.empty() || rest.starts_with('#') || rest.starts_with("//");
}

/// What the columns of a text file mean, by its extension.
enum class TextLayout {
  generic,  // x y z [nx ny nz | r g b]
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
  // Other columns are read only by name: x y z i and x y z r g b nx ny nz are both common.
  return "3 or 6 values (x y z [nx ny nz | r g b]; other columns are read by their names, from "
         "a header line such as \"x y z intensity\" or from --columns)";
}

/// A .pts count line: one non-negative integer alone.
bool is_count_line(const std::vector<std::string_view>& fields, std::size_t& count) {
  if (fields.size() != 1) return false;
  const auto [end, error] =
      std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), count);
  return error == std::errc() && end == fields[0].data() + fields[0].size();
}

/// The names of ReadOptions::columns: split at its commas, semicolons and tabs when it holds one
/// ("x,y,z,Gps Time"), else at its blanks ("x y z intensity"); blanks around a name trimmed.
std::vector<std::string> given_names(std::string_view columns) {
  const bool marked = columns.find_first_of(",;\t") != std::string_view::npos;
  // A line end counts as a blank: a name read with readline() keeps its '\n'.
  const auto blank = [](char c) { return is_blank(c) || c == '\n'; };
  std::vector<std::string> names;
  std::size_t start = 0;
  for (std::size_t at = 0; at <= columns.size(); ++at) {
    const bool end = at == columns.size() ||
                     (marked ? columns[at] == ',' || columns[at] == ';' || columns[at] == '\t'
                             : blank(columns[at]));
    if (!end) continue;
    std::string_view name = columns.substr(start, at - start);
    while (!name.empty() && blank(name.front())) name.remove_prefix(1);
    while (!name.empty() && blank(name.back())) name.remove_suffix(1);
    if (!name.empty() || marked) names.emplace_back(name);
    start = at + 1;
  }
  return names;
}

/// What a named column holds.
struct NamedColumn {
  enum class Kind { position, normal, colour, scalar } kind;
  std::size_t index;  // the axis (position, normal), colour channel, or scalar
};

/// A header's name, as compared and written: lower case, without quotes, inner blanks made '_'
/// (a PLY property name holds no blank).
std::string column_name(std::string_view field) {
  std::string name = to_lower(field);
  std::erase(name, '"');
  std::erase(name, '\'');
  for (char& c : name) {
    if (is_blank(c)) c = '_';
  }
  return name;
}

int axis_of(const std::string& name, const std::array<const char*, 3>& names) {
  for (int axis = 0; axis < 3; ++axis) {
    if (name == names[axis]) return axis;
  }
  return -1;
}

class TextReader {
 public:
  TextReader(const std::filesystem::path& path, std::string_view bytes, std::string_view columns)
      : path_(path), lines_(bytes), layout_(layout_of(path)), given_(columns) {}

  PointCloud read() {
    std::string_view line;
    bool first_line = true;  // the first non-comment line is not read yet
    while (lines_.next(line)) {
      if (lines_.line_number() == 1 && read_separator_hint(line)) continue;
      if (is_comment_or_blank(line)) {
        if (!header_taken_) remember_comment_header(line);
        continue;
      }
      if (first_line) {
        first_line = false;
        if (all_names(line)) {  // CSV header
          header_ = {line, lines_.line_number(), false};
          continue;
        }
      }
      decide_separators(line);
      split_fields(line, separators_, fields_);
      if (fields_.empty()) continue;  // a line of commas only
      // A count line starts the file, and each further scan of a .pts that starts with one.
      std::size_t count = 0;
      const bool count_allowed = has_count_ ? layout_ == TextLayout::pts : cloud_.positions.empty();
      if (count_allowed && is_count_line(fields_, count)) {
        start_scan(count);
        continue;
      }
      if (!header_taken_) take_header_for(line);
      add_point(line);
    }
    if (cloud_.positions.empty()) fail(path_, "contains no points");
    end_scan("the end of the file");
    colours_from_normals();
    move_columns();
    // Decimal normals are kept as parsed, as the named scalars are: a float would drop digits.
    cloud_.double_normals = cloud_.has_normals();
    return std::move(cloud_);
  }

 private:
  /// A header line, or the text of a "//" comment just before the data.
  struct Header {
    std::string_view text;
    std::size_t line = 0;
    bool comment = false;
  };

  [[noreturn]] void fail_line(const std::string& message) const {
    fail(path_, fmt::format("line {}: {}", lines_.line_number(), message));
  }

  /// The separators, from the first data line that shows them.
  void decide_separators(std::string_view line) {
    if (separators_ != Separators::undecided) return;
    std::string_view ambiguous;
    separators_ = separators_of(line, ambiguous);
    if (!ambiguous.empty()) {
      fail_line(fmt::format(
          "cannot tell decimal commas from separators in {}: write the values with decimal "
          "points, or separate them with ';' (thousands grouping is not read)",
          quote_token(ambiguous)));
    }
    if (separators_ != Separators::undecided) separators_line_ = lines_.line_number();
  }

  /// Excel's "sep=;" first line, which names the separator: ';' and a tab make commas decimal
  /// points, ',' makes them separators. Without it the line was taken as a header.
  bool read_separator_hint(std::string_view line) {
    if (line.ends_with('\r')) line.remove_suffix(1);
    if (line.size() != 5 || to_lower(line.substr(0, 4)) != "sep=") return false;
    switch (line[4]) {
      case ';':
        separators_ = Separators::semicolons;
        break;
      case '\t':
        separators_ = Separators::blanks;
        break;
      case ',':
        separators_ = Separators::blanks_and_commas;
        break;
      default:
        fail_line(fmt::format("the separator {} is not read: use ';', ',' or a tab",
                              quote_token(line.substr(4))));
    }
    separators_line_ = 1;
    return true;
  }

  /// What a column-count error says of the commas of its line: how the file reads them.
  std::string comma_note(std::string_view line) const {
    if (line.find(',') == std::string_view::npos || separators_line_ == 0) return "";
    return fmt::format(" (commas {} in this file, as line {} decided)",
                       decimal_commas(separators_) ? "are decimal points" : "separate values",
                       separators_line_);
  }

  /// A count line: the scan before it must hold what its own count line declared.
  void start_scan(std::size_t count) {
    end_scan(fmt::format("the count line on line {}", lines_.line_number()));
    has_count_ = true;
    declared_ = count;
    scan_start_ = cloud_.positions.size();
    count_line_ = lines_.line_number();
  }

  void end_scan(const std::string& until) const {
    const std::size_t held = cloud_.positions.size() - scan_start_;
    if (!has_count_ || held == declared_) return;
    fail(path_, fmt::format("line {}: the count line declares {} points, found {} up to {}",
                            count_line_, declared_, held, until));
  }

  /// The last "//" or "#" comment before the first point (CloudCompare's "//X,Y,Z,R,G,B",
  /// numpy.savetxt's "# x y z r g b"), unless a header line came first: a header, if the first
  /// point line agrees (take_header_for).
  void remember_comment_header(std::string_view line) {
    if (!header_.text.empty()) return;  // a header line came first
    std::size_t at = 0;
    while (at < line.size() && is_blank(line[at])) ++at;
    if (at == line.size()) return;  // a blank line
    at += line.substr(at).starts_with("//") ? 2 : 1;
    comments_.push_back({line.substr(at), lines_.line_number(), true});
  }

  /// The header, if any, split as the first point `line` is: a header line always (it maps the
  /// columns when it names them), a comment when it has as many names as `line` has values, none
  /// of them a number.
  void take_header_for(std::string_view line) {
    header_taken_ = true;
    if (!given_.empty()) return take_given_columns(line);
    if (!header_.text.empty()) {
      take_header(header_names(header_.text, line, separators_, fields_.size()));
      return;
    }
    // The last comment that agrees: "//X,Y,Z,R,G,B" under "# exported by ..." still counts.
    for (auto comment = comments_.rbegin(); comment != comments_.rend(); ++comment) {
      const std::vector<std::string> names = comment_names(*comment, line);
      if (names.size() != fields_.size()) continue;  // a comment
      header_ = *comment;
      take_header(names);
      return;
    }
  }

  /// A comment's names, split as the first point `line` is, or none when one of them is a
  /// number (then it is a comment, not a header).
  std::vector<std::string> comment_names(const Header& comment, std::string_view line) const {
    std::vector<std::string> names = header_names(comment.text, line, separators_, fields_.size());
    double ignored;
    const bool all_names = std::none_of(
        names.begin(), names.end(), [&](const std::string& n) { return parse_double(n, ignored); });
    if (!all_names) names.clear();
    return names;
  }

  /// The columns the caller named (ReadOptions::columns), in place of any header of the file's
  /// own: they must name every value of the first point `line` and say where x, y and z are.
  void take_given_columns(std::string_view line) {
    const std::vector<std::string> names = given_names(given_);
    if (std::find(names.begin(), names.end(), std::string()) != names.end()) {
      fail(path_, fmt::format("the given columns {} hold an empty name", quote_token(given_)));
    }
    if (names.size() != fields_.size()) {
      fail_line(fmt::format("the given columns name {} values ({}), the line has {}{}",
                            names.size(), quote_token(given_), fields_.size(), comma_note(line)));
    }
    header_ = {given_, 0, false};
    take_header(names);
    if (named_.empty()) {
      fail(path_,
           fmt::format("the given columns {} name no x, y and z (nor the normals or colours, "
                       "the position then being the first three)",
                       quote_token(given_)));
    }
  }

  /// The header as its errors name it, with its verb: "line 3: the header names" or "the given
  /// columns name".
  std::string header_names_text() const {
    return given_.empty() ? fmt::format("line {}: the header names", header_.line)
                          : "the given columns name";
  }

  /// Maps the columns by a header's names: when it names x, y and z, or (as
  /// "Easting,Northing,Elevation,R,G,B" does) names all three of the normals or colours and
  /// every column, the first three columns being the position then. Else the header is only
  /// skipped.
  void take_header(const std::vector<std::string>& fields) {
    const bool fixed_layout = layout_ == TextLayout::xyzn || layout_ == TextLayout::xyzrgb;
    if (fixed_layout && given_.empty()) return;  // the extension names the columns
    std::vector<std::string> names;
    for (const std::string& field : fields) names.push_back(column_name(field));
    constexpr std::array<const char*, 3> kPosition = {"x", "y", "z"};
    // CloudCompare's Nx, PDAL's NormalX, PCL's normal_x.
    constexpr std::array<std::array<const char*, 3>, 3> kNormals = {
        {{"nx", "ny", "nz"},
         {"normalx", "normaly", "normalz"},
         {"normal_x", "normal_y", "normal_z"}}};
    constexpr std::array<const char*, 3> kShort = {"r", "g", "b"};
    constexpr std::array<const char*, 3> kColour = {"red", "green", "blue"};
    const auto count = [&](const std::array<const char*, 3>& set) {
      int found = 0;
      for (const std::string& name : names) found += axis_of(name, set) >= 0 ? 1 : 0;
      return found;
    };
    const std::array<const char*, 3>* whole = nullptr;  // the set of the normals' names
    for (const auto& set : kNormals) {
      if (count(set) != 3) continue;
      if (whole != nullptr) {  // two whole sets: one would be scalars named nx ...
        fail(path_, fmt::format("{} the normals twice ({} and {})", header_names_text(),
                                (*whole)[0], set[0]));
      }
      whole = &set;
    }
    const auto* normal_names = whole != nullptr ? whole : &kNormals[0];
    const bool normals = count(*normal_names) == 3;
    const bool colours = count(kShort) == 3 || count(kColour) == 3;
    const bool named_xyz = std::all_of(kPosition.begin(), kPosition.end(), [&](const char* axis) {
      return std::find(names.begin(), names.end(), axis) != names.end();
    });
    // Without x y z the first three columns are the position, so they must not be named as
    // normals or colours themselves ("nx ny nz a b c" names no position).
    const bool first_three_free =
        names.size() >= 3 &&
        std::all_of(names.begin(), names.begin() + 3, [&](const std::string& name) {
          return axis_of(name, *normal_names) < 0 && axis_of(name, kShort) < 0 &&
                 axis_of(name, kColour) < 0;
        });
    if (!named_xyz &&
        (!(normals || colours) || !first_three_free || names.size() != fields_.size())) {
      return;
    }
    std::unordered_set<std::string_view> seen;  // not a scan of the earlier names: quadratic
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (!seen.insert(names[c]).second) {
        fail(path_,
             fmt::format("{} the column {} twice", header_names_text(), quote_token(fields[c])));
      }
    }
    for (std::size_t c = 0; c < names.size(); ++c) {
      const std::string& name = names[c];
      int axis = named_xyz ? axis_of(name, kPosition) : c < 3 ? int(c) : -1;
      if (axis >= 0) {
        named_.push_back({NamedColumn::Kind::position, std::size_t(axis)});
      } else if (normals && (axis = axis_of(name, *normal_names)) >= 0) {
        named_.push_back({NamedColumn::Kind::normal, std::size_t(axis)});
      } else if (colours && (axis = std::max(axis_of(name, kShort), axis_of(name, kColour))) >= 0) {
        named_.push_back({NamedColumn::Kind::colour, std::size_t(axis)});
      } else {
        named_.push_back({NamedColumn::Kind::scalar, named_scalars_.size()});
        named_scalars_.push_back({name, {}, ScalarType::float64});
      }
    }
    check_one_column_each(fields);
    columns_ = names.size();
    columns_line_ = given_.empty() ? header_.line : lines_.line_number();
  }

  /// Refuses two columns for one coordinate, normal component or colour channel: "r" and "red"
  /// both name the red channel, and one of them would be lost.
  void check_one_column_each(const std::vector<std::string>& fields) const {
    constexpr std::array<std::array<const char*, 3>, 3> kWhat = {
        {{"x", "y", "z"},
         {"the normal's x", "the normal's y", "the normal's z"},
         {"red", "green", "blue"}}};
    std::array<std::array<int, 3>, 3> column;
    for (auto& kind : column) kind.fill(-1);
    for (std::size_t c = 0; c < named_.size(); ++c) {
      const NamedColumn& named = named_[c];
      if (named.kind == NamedColumn::Kind::scalar) continue;
      int& first = column[static_cast<std::size_t>(named.kind)][named.index];
      if (first >= 0) {
        fail(path_, fmt::format("{} {} twice ({} and {})", header_names_text(),
                                kWhat[static_cast<std::size_t>(named.kind)][named.index],
                                quote_token(fields[std::size_t(first)]), quote_token(fields[c])));
      }
      first = static_cast<int>(c);
    }
  }

  /// Whether `field` reads as a '.'-grouped integer, "1.234" or "-12.345": 1-3 digits, then
  /// groups of '.' and 3 digits ("1.234.567" is no number, refused before). "3.25" or
  /// "123456.5" cannot be a grouping.
  static bool looks_grouped(std::string_view field) {
    if (!field.empty() && (field[0] == '-' || field[0] == '+')) field.remove_prefix(1);
    const auto digit = [](char c) { return c >= '0' && c <= '9'; };
    const std::size_t first = field.find('.');
    if (first == 0 || first > 3 || first == std::string_view::npos) return false;
    if (!std::all_of(field.begin(), field.begin() + static_cast<std::ptrdiff_t>(first), digit)) {
      return false;
    }
    const std::string_view groups = field.substr(first);
    if (groups.size() % 4 != 0) return false;
    for (std::size_t at = 0; at < groups.size(); at += 4) {
      if (groups[at] != '.' || !digit(groups[at + 1]) || !digit(groups[at + 2]) ||
          !digit(groups[at + 3])) {
        return false;
      }
    }
    return true;
  }

  /// The number `field` of the current line. Where commas are decimal points, a value shaped as
  /// a '.'-grouped integer in a file with decimal commas is ambiguous ("1.234;5;6,5": 1234 in
  /// Germany, 1.234 here): refused, as "1.234,56" is. Other '.' values ("3.25") are decimals.
  double value_of(std::string_view field) {
    double value = 0.0;
    if (!parse_value(field, separators_, value)) {
      fail_line(fmt::format("non-number {}", quote_token(field)));
    }
    if (!decimal_commas(separators_)) return value;
    if (field.find(',') != std::string_view::npos && comma_line_ == 0) {
      comma_line_ = lines_.line_number();
    }
    if (point_line_ == 0 && looks_grouped(field)) {
      point_line_ = lines_.line_number();
      grouped_ = std::string(field);
    }
    if (comma_line_ != 0 && point_line_ != 0) {
      fail_line(fmt::format(
          "line {} has a decimal comma and line {} the value {}, a thousands grouping or a "
          "decimal point: write the values with one decimal separator (grouping is not read)",
          comma_line_, point_line_, quote_token(grouped_)));
    }
    return value;
  }

  /// A data line of a file whose header named its columns.
  void add_named_point() {
    Eigen::Vector3d position, normal;
    std::array<double, 3> colour{};
    bool coloured = false;
    for (std::size_t c = 0; c < columns_; ++c) {
      const double value = value_of(fields_[c]);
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

  /// For a first point line of a count no layout takes: the last comment before it that reads as
  /// names, x, y and z among them (as take_header compares them: "X" or "\"x\"" is x), but was
  /// no header, since their count differs from the line's values (numpy's "# x y z Reflectance
  /// (dB)" split at blanks). The column-count error had only suggested a header, which the file
  /// seemed to have.
  std::string comment_header_note(std::string_view line) const {
    if (!header_.text.empty() || !given_.empty()) return {};
    for (auto comment = comments_.rbegin(); comment != comments_.rend(); ++comment) {
      const std::vector<std::string> names = comment_names(*comment, line);
      const auto names_axis = [&](const char* axis) {
        return std::any_of(names.begin(), names.end(),
                           [&](const std::string& n) { return column_name(n) == axis; });
      };
      if (!names_axis("x") || !names_axis("y") || !names_axis("z")) continue;
      return fmt::format(
          "; the comment on line {} reads as {} names for these {} values, so it was no header: "
          "name the columns with --columns, one name per value",
          comment->line, names.size(), fields_.size());
    }
    return {};
  }

  void check_column_count(std::string_view line) {
    if (columns_ == 0) {
      const std::vector<std::size_t> allowed = allowed_columns(layout_);
      if (std::find(allowed.begin(), allowed.end(), fields_.size()) == allowed.end()) {
        fail_line(fmt::format("expected {}, found {}{}{}", columns_text(layout_), fields_.size(),
                              comma_note(line), comment_header_note(line)));
      }
      columns_ = fields_.size();
      columns_line_ = lines_.line_number();
    } else if (fields_.size() != columns_) {
      fail_line(fmt::format("expected {} values as on line {}, found {}{}", columns_, columns_line_,
                            fields_.size(), comma_note(line)));
    }
  }

  void add_point(std::string_view line) {
    check_column_count(line);
    if (!named_.empty()) return add_named_point();
    std::array<double, 7> values{};
    for (std::size_t i = 0; i < columns_; ++i) values[i] = value_of(fields_[i]);
    const Eigen::Vector3d position(values[0], values[1], values[2]);
    if (!position.allFinite()) fail_line("non-finite coordinate");
    cloud_.positions.push_back(position);
    if (columns_ == 6 && layout_ != TextLayout::xyzrgb) {
      cloud_.normals.emplace_back(values[3], values[4], values[5]);
    } else if (columns_ == 6) {  // Open3D's colours in [0, 1]: made uchar in move_columns
      for (int c = 0; c < 3; ++c) colours_[c].push_back(values[3 + c]);
    } else if (columns_ >= 4) {  // .pts: intensity, then uchar colours
      intensity_.push_back(values[3]);
      for (int c = 0; c < 3 && columns_ == 7; ++c) colours_[c].push_back(values[4 + c]);
    }
  }

  /// Six columns without a header hold normals, unless the last three are 0-255 integers with
  /// some above 1: CloudCompare's and most scanners' "x y z r g b", whose colours were read as
  /// normals. A normal's components are at most 1, so unit normals, integer ones included, stay.
  void colours_from_normals() {
    const bool named_layout = layout_ == TextLayout::xyzn || layout_ == TextLayout::xyzrgb;
    if (!named_.empty() || columns_ != 6 || named_layout) return;
    bool above_one = false;
    for (const Eigen::Vector3d& n : cloud_.normals) {
      for (const double v : n) {
        if (!(v >= 0.0 && v <= 255.0 && v == std::floor(v))) return;
        above_one = above_one || v > 1.0;
      }
    }
    if (!above_one) return;
    for (int c = 0; c < 3; ++c) {
      colours_[c].reserve(cloud_.normals.size());
      for (const Eigen::Vector3d& n : cloud_.normals) colours_[c].push_back(n[c]);
    }
    cloud_.normals = {};
  }

  /// The intensity and colour columns become scalar fields, then the named ones.
  void move_columns() {
    if (!intensity_.empty()) {
      cloud_.scalars.push_back({"intensity", std::move(intensity_), ScalarType::float32});
    }
    constexpr std::array<const char*, 3> kNames = {"red", "green", "blue"};
    const auto all = [&](auto test) {
      return std::all_of(colours_.begin(), colours_.end(), [&](const std::vector<double>& values) {
        return std::all_of(values.begin(), values.end(), test);
      });
    };
    // Open3D's .xyzrgb colours in [0, 1] become uchar like its PLY writer's; a file of 0-255
    // colours under that name is taken as it is (multiplied, they wrapped as bytes).
    if (layout_ == TextLayout::xyzrgb && all([](double v) { return v >= 0.0 && v <= 1.0; })) {
      for (std::vector<double>& values : colours_) {
        for (double& v : values) v = std::round(255.0 * v);
      }
    }
    // Colours are uchar when they are 0-255 integers, as Leica's and CloudCompare's; any others
    // (in [0, 1], 16-bit, negative) stay as they are, float32.
    const bool bytes = all([](double v) { return v >= 0.0 && v <= 255.0 && v == std::floor(v); });
    for (int c = 0; c < 3; ++c) {
      if (colours_[c].empty()) continue;
      cloud_.scalars.push_back(
          {kNames[c], std::move(colours_[c]), bytes ? ScalarType::uint8 : ScalarType::float32});
    }
    for (ScalarField& field : named_scalars_) cloud_.scalars.push_back(std::move(field));
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  std::vector<std::string_view> fields_;
  std::size_t columns_ = 0;
  std::size_t columns_line_ = 0;
  TextLayout layout_;
  std::string_view given_;  // the caller's column names (ReadOptions::columns), or empty
  Separators separators_ = Separators::undecided;
  std::size_t separators_line_ = 0;  // the line that decided them, or 0
  Header header_;                    // the header line, or the comment taken as the header
  std::vector<Header> comments_;     // the comments before the first point, header candidates
  bool header_taken_ = false;        // the header was matched against the first data line
  bool has_count_ = false;           // a .pts count line was read
  std::size_t declared_ = 0;         // the count the last one declares
  std::size_t scan_start_ = 0;       // the index of its scan's first point
  std::size_t count_line_ = 0;       // its line number
  std::size_t comma_line_ = 0;  // the first line with a decimal comma, where commas are decimal
  std::size_t point_line_ = 0;  // the first line with a '.'-grouped value there
  std::string grouped_;         // that value
  std::vector<double> intensity_;
  std::array<std::vector<double>, 3> colours_;
  std::vector<NamedColumn> named_;          // by the header's names, or empty
  std::vector<ScalarField> named_scalars_;  // the named columns that are no x y z, normal, colour
  PointCloud cloud_;
};

}  // namespace

PointCloud read_text_point_cloud(const std::filesystem::path& path, std::string_view bytes,
                                 std::string_view columns) {
  if (bytes.starts_with("\xFF\xFE") || bytes.starts_with("\xFE\xFF")) {
    fail(path, "UTF-16 text (it starts with a byte order mark FF FE or FE FF): save it as UTF-8");
  }
  // Classic Mac OS ends lines with CR alone: "1 2 3\r4 5 6\r" was one point with a normal.
  std::string lines;
  if (bytes.find('\n') == std::string_view::npos && bytes.find('\r') != std::string_view::npos) {
    lines.assign(bytes);
    std::replace(lines.begin(), lines.end(), '\r', '\n');
    bytes = lines;
  }
  // The byte order mark that Windows tools put first: "non-number '\xef\xbb\xbf0.0'" otherwise.
  if (bytes.starts_with("\xEF\xBB\xBF")) bytes.remove_prefix(3);
  return TextReader(path, bytes, columns).read();
}

}  // namespace vbnoise::io::detail
