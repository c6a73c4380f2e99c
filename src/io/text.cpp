// Text point sets (.xyz .txt .csv .pts .pwn .asc): one point per line, "x y z" or
// "x y z nx ny nz", values separated by blanks and/or commas (runs of separators count as one).
// Blank lines and lines whose first non-blank characters are '#' or '//' are comments. The first
// non-comment line is skipped when none of its values is a number (a CSV header "x,y,z").
// Every data line must have the column count of the first one, 3 or 6; anything else is an error
// naming the line (no per-point colours or intensities, no leading point-count line).
#include <fmt/format.h>
#include <array>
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
      : path_(path), lines_(bytes) {}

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
      }
      add_point();
    }
    if (cloud_.positions.empty()) fail(path_, "contains no points");
    return std::move(cloud_);
  }

 private:
  [[noreturn]] void fail_line(const std::string& message) const {
    fail(path_, fmt::format("line {}: {}", lines_.line_number(), message));
  }

  void check_column_count() {
    if (columns_ == 0) {
      if (fields_.size() != 3 && fields_.size() != 6) {
        fail_line(
            fmt::format("expected 3 or 6 values (x y z [nx ny nz]), found {}", fields_.size()));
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
    std::array<double, 6> values{};
    for (std::size_t i = 0; i < columns_; ++i) {
      if (!parse_double(fields_[i], values[i])) {
        fail_line(fmt::format("non-number {}", quote_token(fields_[i])));
      }
    }
    const Eigen::Vector3d position(values[0], values[1], values[2]);
    if (!position.allFinite()) fail_line("non-finite coordinate");
    cloud_.positions.push_back(position);
    if (columns_ == 6) cloud_.normals.emplace_back(values[3], values[4], values[5]);
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  std::vector<std::string_view> fields_;
  std::size_t columns_ = 0;
  std::size_t columns_line_ = 0;
  PointCloud cloud_;
};

}  // namespace

PointCloud read_text_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  return TextReader(path, bytes).read();
}

}  // namespace vbnoise::io::detail
