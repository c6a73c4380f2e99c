// Text point sets (.xyz .txt .csv .pts .pwn .asc): one point per line, "x y z" or
// "x y z nx ny nz", values separated by blanks and/or commas (runs of separators count as one).
// Blank lines and lines whose first non-blank characters are '#' or '//' are comments. The first
// non-comment line is skipped when none of its values is a number (a CSV header "x,y,z").
// Every data line must have the column count of the first one; anything else is an error
// naming the line. Open3D's text formats, as Open3D writes them: .xyzn (x y z nx ny nz),
// .xyzrgb (x y z r g b, colours in [0, 1], kept as uchar red green blue like Open3D's PLY
// writer) and .pts (a first line with the point count, checked; then x y z, x y z i, or
// x y z i r g b with uchar colours, as Leica PTS; 6 values are x y z nx ny nz as before).
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <vector>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

bool is_separator(char c) {
  return is_blank(c) || c == ',';
}

bool is_comment_or_blank(std::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && is_blank(line[i])) ++i;
  const std::string_view rest = line.substr(i);
  return rest.empty() || rest.starts_with('#') || rest.starts_with("//");
}

void split_fields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_separator(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_separator(line[i])) ++i;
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

bool none_numeric(const std::vector<std::string_view>& fields) {
  double ignored;
  for (std::string_view field : fields) {
    if (parse_double(field, ignored)) return false;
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
    while (lines_.next(line)) {
      if (is_comment_or_blank(line)) continue;
      split_fields(line, fields_);
      if (fields_.empty()) continue;  // a line of commas only
      if (first_data_line) {
        first_data_line = false;
        if (none_numeric(fields_)) continue;  // CSV header
        if (layout_ == TextLayout::pts && is_count_line(fields_, declared_)) {
          has_count_ = true;
          continue;
        }
      }
      add_point();
    }
    if (cloud_.positions.empty()) fail(path_, "contains no points");
    if (has_count_ && declared_ != cloud_.positions.size()) {
      fail(path_, fmt::format("the count line declares {} points, the file holds {}", declared_,
                              cloud_.positions.size()));
    }
    move_columns();
    return std::move(cloud_);
  }

 private:
  [[noreturn]] void fail_line(const std::string& message) const {
    fail(path_, fmt::format("line {}: {}", lines_.line_number(), message));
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
    std::array<double, 7> values{};
    for (std::size_t i = 0; i < columns_; ++i) {
      if (!parse_double(fields_[i], values[i])) {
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

  /// The intensity and colour columns become scalar fields.
  void move_columns() {
    if (!intensity_.empty()) {
      cloud_.scalars.push_back({"intensity", std::move(intensity_), ScalarType::float32});
    }
    constexpr std::array<const char*, 3> kNames = {"red", "green", "blue"};
    for (int c = 0; c < 3; ++c) {
      if (colours_[c].empty()) continue;
      cloud_.scalars.push_back({kNames[c], std::move(colours_[c]), ScalarType::uint8});
    }
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  std::vector<std::string_view> fields_;
  std::size_t columns_ = 0;
  std::size_t columns_line_ = 0;
  TextLayout layout_;
  bool has_count_ = false;    // a .pts count line was read
  std::size_t declared_ = 0;  // the count it declares
  std::vector<double> intensity_;
  std::array<std::vector<double>, 3> colours_;
  PointCloud cloud_;
};

}  // namespace

PointCloud read_text_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  return TextReader(path, bytes).read();
}

}  // namespace vbnoise::io::detail
