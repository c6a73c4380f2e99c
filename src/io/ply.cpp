// PLY 1.x reader: ascii, binary_little_endian and binary_big_endian; all eight scalar types under
// both their names (char/int8 ... double/float64); list properties in any element; any number of
// elements in any order. read_point_cloud keeps the `vertex` element: x, y, z (required), nx, ny,
// nz (as normals only when all three are present) and every other scalar property as a
// ScalarField; list properties are skipped. read_mesh also reads the `face` element's
// vertex_indices (or vertex_index) list and splits polygons into triangle fans.
// Ascii bodies are read one element instance per line, as every PLY writer emits them, and each
// value keeps its decimal text's double value whatever the declared type (a "float" 0.1 stays 0.1).
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <unordered_set>
#include <vector>

#include "ply_format.hpp"

namespace vbnoise::io::detail {
namespace {

// ---------------------------------------------------------------- header

bool is_integer(PlyType type) {
  return type != PlyType::Float32 && type != PlyType::Float64;
}

std::optional<PlyType> parse_type(std::string_view name) {
  struct Entry {
    std::string_view name;
    PlyType type;
  };
  static constexpr std::array<Entry, 16> kNames = {{
      {"char", PlyType::Int8},
      {"int8", PlyType::Int8},
      {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},
      {"short", PlyType::Int16},
      {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},
      {"uint16", PlyType::UInt16},
      {"int", PlyType::Int32},
      {"int32", PlyType::Int32},
      {"uint", PlyType::UInt32},
      {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},
      {"float32", PlyType::Float32},
      {"double", PlyType::Float64},
      {"float64", PlyType::Float64},
  }};
  for (const Entry& entry : kNames) {
    if (entry.name == name) return entry.type;
  }
  return std::nullopt;
}

std::vector<std::string_view> split_blanks(std::string_view line) {
  std::vector<std::string_view> tokens;
  detail::split_blanks(line, tokens);
  return tokens;
}

class HeaderParser {
 public:
  HeaderParser(const std::filesystem::path& path, std::string_view bytes)
      : path_(path), lines_(bytes) {}

  PlyHeader parse() {
    std::string_view line;
    if (!lines_.next(line) || split_blanks(line) != std::vector<std::string_view>{"ply"}) {
      fail(path_, "not a PLY file (bad magic, expected 'ply' on the first line)");
    }
    bool has_format = false;
    while (lines_.next(line)) {
      const std::vector<std::string_view> tokens = split_blanks(line);
      if (!tokens.empty() && (tokens[0] == "comment" || tokens[0] == "obj_info")) {
        keep_comment(line);
        continue;
      }
      if (tokens.empty()) continue;
      if (tokens[0] == "end_header") {
        if (!has_format) fail_line("missing format line");
        header_.body_offset = lines_.offset();
        header_.header_line_count = lines_.line_number();
        return std::move(header_);
      }
      if (tokens[0] == "format") {
        parse_format(tokens);
        has_format = true;
      } else if (tokens[0] == "element") {
        parse_element(tokens);
      } else if (tokens[0] == "property") {
        parse_property(tokens);
      } else {
        fail_line(fmt::format("unknown header keyword {}", quote_token(tokens[0])));
      }
    }
    fail(path_, "missing end_header");
  }

 private:
  [[noreturn]] void fail_line(const std::string& message) const {
    fail(path_, fmt::format("header line {}: {}", lines_.line_number(), message));
  }

  /// A comment or obj_info line, kept for the output: leading blanks and a CRLF's CR dropped,
  /// other control characters but tabs made blanks (a CR or NUL inside would end the line for
  /// some readers of the output).
  void keep_comment(std::string_view line) {
    while (!line.empty() && is_blank(line.front())) line.remove_prefix(1);
    if (line.ends_with('\r')) line.remove_suffix(1);
    std::string kept(line);
    for (char& c : kept) {
      if ((static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f) c = ' ';
    }
    header_.comments.push_back(std::move(kept));
  }

  void parse_format(const std::vector<std::string_view>& tokens) {
    if (tokens.size() != 3) fail_line("expected 'format FORMAT 1.0'");
    if (tokens[1] == "ascii") {
      header_.format = PlyFormat::Ascii;
    } else if (tokens[1] == "binary_little_endian") {
      header_.format = PlyFormat::BinaryLittleEndian;
    } else if (tokens[1] == "binary_big_endian") {
      header_.format = PlyFormat::BinaryBigEndian;
    } else {
      fail_line(fmt::format("unknown format {}", quote_token(tokens[1])));
    }
    if (!tokens[2].starts_with("1.")) {
      fail_line(fmt::format("unsupported PLY version {}", quote_token(tokens[2])));
    }
  }

  void parse_element(const std::vector<std::string_view>& tokens) {
    if (tokens.size() != 3) fail_line("expected 'element NAME COUNT'");
    PlyElement element;
    element.name = std::string(tokens[1]);
    const auto [end, error] =
        std::from_chars(tokens[2].data(), tokens[2].data() + tokens[2].size(), element.count);
    if (error != std::errc() || end != tokens[2].data() + tokens[2].size()) {
      fail_line(fmt::format("bad element count {}", quote_token(tokens[2])));
    }
    // Sets, not scans of the earlier names: 200,000 elements had taken minutes.
    if (!element_names_.insert(element.name).second) {
      fail_line(fmt::format("duplicate element {}", element.name));
    }
    property_names_.clear();
    header_.elements.push_back(std::move(element));
  }

  PlyType type_or_fail(std::string_view name) const {
    const std::optional<PlyType> type = parse_type(name);
    if (!type) fail_line(fmt::format("unknown type {}", quote_token(name)));
    return *type;
  }

  void parse_property(const std::vector<std::string_view>& tokens) {
    if (header_.elements.empty()) fail_line("property before any element");
    PlyProperty property;
    if (tokens.size() == 5 && tokens[1] == "list") {
      property.is_list = true;
      property.count_type = type_or_fail(tokens[2]);
      property.type = type_or_fail(tokens[3]);
      property.name = std::string(tokens[4]);
      if (!is_integer(property.count_type)) fail_line("list count type must be an integer type");
    } else if (tokens.size() == 3 && tokens[1] != "list") {
      property.type = type_or_fail(tokens[1]);
      property.name = std::string(tokens[2]);
    } else {
      fail_line("expected 'property TYPE NAME' or 'property list COUNT_TYPE ITEM_TYPE NAME'");
    }
    PlyElement& element = header_.elements.back();
    if (!property_names_.insert(property.name).second) {
      fail_line(fmt::format("duplicate property {} in element {}", property.name, element.name));
    }
    element.properties.push_back(std::move(property));
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  PlyHeader header_;
  std::unordered_set<std::string> element_names_;   // of header_.elements
  std::unordered_set<std::string> property_names_;  // of the last element's properties
};

}  // namespace

PlyHeader parse_ply_header(const std::filesystem::path& path, std::string_view bytes) {
  return HeaderParser(path, bytes).parse();
}

namespace {

// ---------------------------------------------------------------- body

/// Where the values of one element go: a column per scalar property (nullptr: dropped) and at
/// most one captured list (the face indices), flattened as sizes + items.
struct ElementSink {
  std::vector<std::vector<double>*> scalar_columns;  // one per property
  int captured_list = -1;                            // property index, or -1
  std::vector<std::uint32_t>* list_sizes = nullptr;
  std::vector<double>* list_items = nullptr;

  bool captures_anything() const {
    return captured_list >= 0 ||
           std::any_of(scalar_columns.begin(), scalar_columns.end(),
                       [](const std::vector<double>* column) { return column != nullptr; });
  }
};

template <typename T>
T load(const char* bytes, bool swap) {
  std::array<char, sizeof(T)> raw;
  std::memcpy(raw.data(), bytes, sizeof(T));
  if (swap) std::reverse(raw.begin(), raw.end());
  T value;
  std::memcpy(&value, raw.data(), sizeof(T));
  return value;
}

}  // namespace

double decode_ply_scalar(const char* bytes, PlyType type, bool swap) {
  switch (type) {
    case PlyType::Int8:
      return load<std::int8_t>(bytes, swap);
    case PlyType::UInt8:
      return load<std::uint8_t>(bytes, swap);
    case PlyType::Int16:
      return load<std::int16_t>(bytes, swap);
    case PlyType::UInt16:
      return load<std::uint16_t>(bytes, swap);
    case PlyType::Int32:
      return load<std::int32_t>(bytes, swap);
    case PlyType::UInt32:
      return load<std::uint32_t>(bytes, swap);
    case PlyType::Float32:
      return load<float>(bytes, swap);
    case PlyType::Float64:
      return load<double>(bytes, swap);
  }
  return 0.0;
}

namespace {

class BinaryCursor {
 public:
  BinaryCursor(const std::filesystem::path& path, std::string_view body, bool big_endian)
      : path_(path),
        pos_(body.data()),
        end_(body.data() + body.size()),
        swap_(big_endian != (std::endian::native == std::endian::big)) {}

  std::size_t remaining() const { return static_cast<std::size_t>(end_ - pos_); }
  std::size_t min_item_bytes(const PlyElement& element) const { return element.min_binary_size(); }

  void begin(const PlyElement& element, std::uint64_t index) {
    element_ = &element;
    index_ = index;
  }
  void end() {}

  double scalar(PlyType type) {
    const std::size_t size = ply_type_size(type);
    need(size);
    const double value = decode_ply_scalar(pos_, type, swap_);
    pos_ += size;
    return value;
  }
  /// A list's length, checked against the items the rest of the body can hold: a corrupt
  /// count is a truncation, found before its items are looped over. (A cap of 2^20 had refused
  /// trimesh2's one tristrip of a whole mesh, in memory only.)
  std::uint64_t list_count(PlyType count_type, PlyType item_type) {
    const double count = scalar(count_type);
    if (count < 0 || count != std::floor(count)) {
      fail(path_, fmt::format("bad list length {} at {} {}", count, element_->name, index_));
    }
    if (count > static_cast<double>(remaining() / ply_type_size(item_type))) {
      fail(path_, fmt::format("truncated binary body at {} {}: its list of {} items runs past the "
                              "end of the file",
                              element_->name, index_, count));
    }
    return static_cast<std::uint64_t>(count);
  }
  void skip(PlyType item_type, std::uint64_t count) {
    const std::size_t bytes = ply_type_size(item_type) * count;
    need(bytes);
    pos_ += bytes;
  }

  /// Skips a whole element of fixed-size instances in one step; false if it has lists.
  void finish() const {}  // bytes after the last element are ignored, as PCD's binary are

  bool skip_fixed_element(const PlyElement& element) {
    if (element.has_lists()) return false;
    const std::size_t stride = element.min_binary_size();
    if (element.count > remaining() / stride) {
      fail(path_,
           fmt::format("truncated binary body at {} {}", element.name, remaining() / stride));
    }
    pos_ += stride * element.count;
    return true;
  }

  const std::filesystem::path& path() const { return path_; }

 private:
  void need(std::size_t bytes) const {
    if (remaining() < bytes) {
      fail(path_, fmt::format("truncated binary body at {} {}", element_->name, index_));
    }
  }

  const std::filesystem::path& path_;
  const char* pos_;
  const char* end_;
  bool swap_;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
};

class AsciiCursor {
 public:
  AsciiCursor(const std::filesystem::path& path, std::string_view bytes, const PlyHeader& header)
      : path_(path), lines_(bytes, header.body_offset, header.header_line_count) {}

  std::size_t remaining() const { return lines_.remaining(); }
  /// An ascii instance needs at least one digit and one separator per value.
  std::size_t min_item_bytes(const PlyElement& element) const {
    return 2 * element.properties.size();
  }
  bool skip_fixed_element(const PlyElement&) { return false; }

  /// Lines with values after the last element: a count in the header is too small, and the
  /// points after it were dropped, silently.
  void finish() {
    std::string_view line;
    while (lines_.next(line)) {
      tokens_.clear();
      tokenize(line);
      // NUL padding and a DOS end-of-file mark (0x1A) after the last line carry nothing.
      std::erase_if(tokens_, [](std::string_view token) {
        return token.find_first_not_of(std::string_view("\0\x1a", 2)) == std::string_view::npos;
      });
      if (tokens_.empty()) continue;
      fail(path_, fmt::format("data after the last element (line {}): the header's count of "
                              "element {} is {}",
                              lines_.line_number(), element_ == nullptr ? "" : element_->name,
                              element_ == nullptr ? 0 : element_->count));
    }
  }

  void begin(const PlyElement& element, std::uint64_t index) {
    element_ = &element;
    index_ = index;
    tokens_.clear();
    next_ = 0;
    std::string_view line;
    while (tokens_.empty()) {  // blank lines between instances carry nothing
      if (!lines_.next(line)) {
        fail(path_, fmt::format("truncated ascii body: {}, found end of file", expected_text(0)));
      }
      tokenize(line);
    }
  }
  void end() {
    if (next_ != tokens_.size()) {
      fail(path_, fmt::format("expected {} values at {} {}, found {} (line {})", next_,
                              element_->name, index_, tokens_.size(), lines_.line_number()));
    }
  }

  double scalar(PlyType type) {
    const std::string_view token = take();
    const double value = number(token);
    const auto scalar_type = static_cast<ScalarType>(type);
    if (!holds_value(scalar_type, value)) {
      fail(path_, fmt::format("{} at {} {} (line {}) is no {}: the header's type or the value "
                              "is wrong",
                              token, element_->name, index_, lines_.line_number(),
                              ply_type_name(scalar_type)));
    }
    return value;
  }
  /// A list's length, checked against the values left on the line before its items are read.
  std::uint64_t list_count(PlyType, PlyType) {
    const double count = number(take());
    if (count < 0 || count != std::floor(count)) {
      fail(path_, fmt::format("bad list length {} at {} {} (line {})", count, element_->name,
                              index_, lines_.line_number()));
    }
    if (count > static_cast<double>(tokens_.size() - next_)) {
      // The usual message of a short line, "expected at least N values"; one beyond 2^53 (no
      // count of a line's values) is named as such.
      if (count <= 0x1p53) require(static_cast<std::uint64_t>(count));
      fail(path_, fmt::format("bad list length {} at {} {} (line {})", count, element_->name,
                              index_, lines_.line_number()));
    }
    return static_cast<std::uint64_t>(count);
  }
  void skip(PlyType, std::uint64_t count) {
    require(count);
    next_ += count;
  }

  const std::filesystem::path& path() const { return path_; }

 private:
  double number(std::string_view token) const {
    double value;
    if (!parse_double(token, value)) {
      fail(path_, fmt::format("non-number {} at {} {} (line {})", quote_token(token),
                              element_->name, index_, lines_.line_number()));
    }
    return value;
  }

  void tokenize(std::string_view line) {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      const std::size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      if (i > start) tokens_.push_back(line.substr(start, i - start));
    }
  }

  /// Fails unless `count` more tokens are left on the line.
  void require(std::uint64_t count) const {
    if (tokens_.size() - next_ < count) {
      fail(path_, fmt::format("{}, found {} (line {})", expected_text(next_ + count),
                              tokens_.size(), lines_.line_number()));
    }
  }

  std::string_view take() {
    require(1);
    return tokens_[next_++];
  }

  std::string expected_text(std::uint64_t needed) const {
    const bool exact = !element_->has_lists();
    const std::uint64_t shown =
        exact ? element_->properties.size() : std::max<std::uint64_t>(needed, 1);
    return fmt::format("expected {}{} values at {} {}", exact ? "" : "at least ", shown,
                       element_->name, index_);
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  const PlyElement* element_ = nullptr;
  std::uint64_t index_ = 0;
  std::vector<std::string_view> tokens_;
  std::size_t next_ = 0;
};

template <typename Cursor>
void read_instance(Cursor& cursor, const PlyElement& element, const ElementSink& sink) {
  for (std::size_t p = 0; p < element.properties.size(); ++p) {
    const PlyProperty& property = element.properties[p];
    if (!property.is_list) {
      const double value = cursor.scalar(property.type);
      if (sink.scalar_columns[p] != nullptr) sink.scalar_columns[p]->push_back(value);
      continue;
    }
    const std::uint64_t count = cursor.list_count(property.count_type, property.type);
    if (static_cast<int>(p) != sink.captured_list) {
      cursor.skip(property.type, count);
      continue;
    }
    if (count > std::numeric_limits<std::uint32_t>::max()) {  // 16 GiB of one face's indices
      fail(cursor.path(),
           fmt::format("a list of {} items at {} is more than a face holds", count, element.name));
    }
    sink.list_sizes->push_back(static_cast<std::uint32_t>(count));
    for (std::uint64_t i = 0; i < count; ++i) {
      sink.list_items->push_back(cursor.scalar(property.type));
    }
  }
}

template <typename Cursor>
void read_element(Cursor& cursor, const PlyElement& element, const ElementSink& sink) {
  if (element.properties.empty()) return;  // nothing stored, whatever the count says
  if (!sink.captures_anything() && cursor.skip_fixed_element(element)) return;
  // Reserve no more than the remaining bytes can hold, so a corrupt count cannot exhaust memory.
  const std::size_t min_bytes = std::max<std::size_t>(1, cursor.min_item_bytes(element));
  const std::size_t reserve = static_cast<std::size_t>(
      std::min<std::uint64_t>(element.count, cursor.remaining() / min_bytes + 1));
  for (std::vector<double>* column : sink.scalar_columns) {
    if (column != nullptr) column->reserve(reserve);
  }
  if (sink.list_sizes != nullptr) sink.list_sizes->reserve(reserve);
  for (std::uint64_t i = 0; i < element.count; ++i) {
    cursor.begin(element, i);
    read_instance(cursor, element, sink);
    cursor.end();
  }
}

template <typename Cursor>
void read_body(Cursor& cursor, const PlyHeader& header, const std::vector<ElementSink>& sinks) {
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    read_element(cursor, header.elements[e], sinks[e]);
  }
  cursor.finish();
}

// ---------------------------------------------------------------- assembling the results

struct PlyContent {
  PlyHeader header;
  int vertex_element = -1;
  std::vector<std::vector<double>> vertex_columns;  // one per vertex property (lists: empty)
  std::vector<std::uint32_t> face_sizes;
  std::vector<double> face_items;
};

}  // namespace

int find_ply_element(const PlyHeader& header, std::string_view name) {
  for (std::size_t i = 0; i < header.elements.size(); ++i) {
    if (header.elements[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void require_ply_coordinates(const std::filesystem::path& path, const PlyElement& vertex) {
  for (const char* axis : {"x", "y", "z"}) {
    const int index = vertex.find(axis);
    if (index < 0) fail(path, fmt::format("vertex element has no {} property", axis));
    if (vertex.properties[index].is_list) {
      fail(path, fmt::format("vertex property {} is a list, expected a scalar", axis));
    }
  }
}

PlyVertexFields ply_vertex_fields(const PlyElement& vertex) {
  PlyVertexFields fields;
  auto scalar = [&](std::string_view name) {
    const int index = vertex.find(name);
    return index >= 0 && !vertex.properties[index].is_list ? index : -1;
  };
  for (int axis = 0; axis < 3; ++axis) {
    fields.position[axis] = scalar(std::string_view("xyz").substr(axis, 1));
  }
  // nx ny nz as most writers name them, PCL's normal_x ..., or PDAL's normalx ... (as the text
  // and PCD readers take them); the first complete set.
  static constexpr std::array<std::array<std::string_view, 3>, 3> kNormalNames = {
      {{"nx", "ny", "nz"},
       {"normal_x", "normal_y", "normal_z"},
       {"normalx", "normaly", "normalz"}}};
  const std::array<std::string_view, 3>* normal_names = nullptr;
  for (const auto& names : kNormalNames) {
    const std::array<int, 3> normal = {scalar(names[0]), scalar(names[1]), scalar(names[2])};
    if (normal[0] < 0 || normal[1] < 0 || normal[2] < 0) continue;
    fields.normal = normal;
    normal_names = &names;
    break;
  }
  for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
    const std::string& name = vertex.properties[p].name;
    const bool is_coordinate = name == "x" || name == "y" || name == "z";
    const bool is_normal =
        normal_names != nullptr &&
        std::find(normal_names->begin(), normal_names->end(), name) != normal_names->end();
    if (vertex.properties[p].is_list || is_coordinate || is_normal) continue;
    fields.scalars.push_back(static_cast<int>(p));
  }
  return fields;
}

namespace {

/// The face element's index list property: vertex_indices, or vertex_index as some writers say.
int find_face_index_list(const std::filesystem::path& path, const PlyElement& face) {
  for (const char* name : {"vertex_indices", "vertex_index"}) {
    const int index = face.find(name);
    if (index >= 0 && face.properties[index].is_list) return index;
  }
  fail(path, "face element has no vertex_indices list property");
}

}  // namespace

/// Refuses, before anything is allocated, element counts that the bytes after the header cannot
/// hold, so that a corrupt count costs no memory. A binary instance takes at least its scalars and
/// list counts (while no list came before, the message names the instance where the data ends, as
/// the body reader would); an ascii instance at least a line of one value, 2 bytes.
void check_ply_counts_fit(const std::filesystem::path& path, const PlyHeader& header,
                          std::size_t body_size) {
  const bool ascii = header.format == PlyFormat::Ascii;
  std::uint64_t left = body_size + (ascii ? 1 : 0);  // the last line may lack its '\n'
  bool exact = !ascii;  // `left` is exact while every element so far had a fixed size
  for (const PlyElement& element : header.elements) {
    if (element.properties.empty()) continue;  // nothing is stored, whatever the count says
    const std::uint64_t each = ascii ? 2 : element.min_binary_size();
    exact = exact && !element.has_lists();
    if (element.count <= left / each) {
      left -= element.count * each;
      continue;
    }
    if (exact) {
      fail(path, fmt::format("truncated binary body at {} {} (the header declares {})",
                             element.name, left / each, element.count));
    }
    fail(path, fmt::format("truncated {} body: the header declares {} {} elements, the {} bytes "
                           "after it hold at most {}",
                           ascii ? "ascii" : "binary", element.count, element.name, body_size,
                           left / each));
  }
}

namespace {

PlyContent read_content(const std::filesystem::path& path, std::string_view bytes,
                        bool want_faces) {
  PlyContent content;
  content.header = parse_ply_header(path, bytes);
  const PlyHeader& header = content.header;
  check_ply_counts_fit(path, header, bytes.size() - header.body_offset);
  content.vertex_element = find_ply_element(header, "vertex");
  if (content.vertex_element < 0) fail(path, "no vertex element");
  const PlyElement& vertex = header.elements[content.vertex_element];
  require_ply_coordinates(path, vertex);

  std::vector<ElementSink> sinks(header.elements.size());
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    sinks[e].scalar_columns.assign(header.elements[e].properties.size(), nullptr);
  }
  content.vertex_columns.resize(vertex.properties.size());
  for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
    if (!vertex.properties[p].is_list) {
      sinks[content.vertex_element].scalar_columns[p] = &content.vertex_columns[p];
    }
  }
  if (want_faces) {
    const int face = find_ply_element(header, "face");
    if (face < 0) fail(path, "no face element");
    sinks[face].captured_list = find_face_index_list(path, header.elements[face]);
    sinks[face].list_sizes = &content.face_sizes;
    sinks[face].list_items = &content.face_items;
  }

  const std::string_view body = bytes.substr(header.body_offset);
  if (header.format == PlyFormat::Ascii) {
    AsciiCursor cursor(path, bytes, header);
    read_body(cursor, header, sinks);
  } else {
    BinaryCursor cursor(path, body, header.format == PlyFormat::BinaryBigEndian);
    read_body(cursor, header, sinks);
  }
  return content;
}

PointCloud assemble_cloud(const std::filesystem::path& path, PlyContent& content) {
  const PlyElement& vertex = content.header.elements[content.vertex_element];
  const PlyVertexFields fields = ply_vertex_fields(vertex);
  PointCloud cloud;
  cloud.comments = content.header.comments;
  const std::vector<double>& xs = content.vertex_columns[fields.position[0]];
  const std::vector<double>& ys = content.vertex_columns[fields.position[1]];
  const std::vector<double>& zs = content.vertex_columns[fields.position[2]];
  cloud.positions.resize(xs.size());
  for (std::size_t i = 0; i < xs.size(); ++i) cloud.positions[i] = {xs[i], ys[i], zs[i]};
  check_positions(path, cloud, "vertex");

  if (fields.normal[0] >= 0) {
    const std::vector<double>& nxs = content.vertex_columns[fields.normal[0]];
    const std::vector<double>& nys = content.vertex_columns[fields.normal[1]];
    const std::vector<double>& nzs = content.vertex_columns[fields.normal[2]];
    cloud.normals.resize(nxs.size());
    for (std::size_t i = 0; i < nxs.size(); ++i) cloud.normals[i] = {nxs[i], nys[i], nzs[i]};
    for (const int p : fields.normal) {
      cloud.double_normals |= vertex.properties[p].type == PlyType::Float64;
    }
  }
  for (const int p : fields.scalars) {
    // PlyType and ScalarType list the eight types in the same order.
    const auto type = static_cast<ScalarType>(vertex.properties[p].type);
    cloud.scalars.push_back(
        {vertex.properties[p].name, std::move(content.vertex_columns[p]), type});
  }
  return cloud;
}

std::vector<std::array<int, 3>> triangulate_faces(const std::filesystem::path& path,
                                                  const PlyContent& content,
                                                  std::size_t vertex_count) {
  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(content.face_sizes.size());
  std::size_t item = 0;
  for (std::size_t f = 0; f < content.face_sizes.size(); ++f) {
    const std::size_t size = content.face_sizes[f];
    if (size < 3) fail(path, fmt::format("face {} has {} vertices, at least 3 needed", f, size));
    std::vector<int> corners(size);
    for (std::size_t c = 0; c < size; ++c) {
      const double index = content.face_items[item++];
      if (!(index >= 0 && index < static_cast<double>(vertex_count)) ||
          index != std::floor(index)) {
        fail(path, fmt::format("face {}: vertex index {} out of range ({} vertices)", f, index,
                               vertex_count));
      }
      corners[c] = static_cast<int>(index);
    }
    for (std::size_t c = 1; c + 1 < size; ++c) {
      triangles.push_back({corners[0], corners[c], corners[c + 1]});
    }
  }
  return triangles;
}

}  // namespace

PointCloud read_ply_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  PlyContent content = read_content(path, bytes, false);
  return assemble_cloud(path, content);
}

TriangleMesh read_ply_mesh(const std::filesystem::path& path, std::string_view bytes) {
  PlyContent content = read_content(path, bytes, true);
  TriangleMesh mesh;
  mesh.vertices = assemble_cloud(path, content);
  if (mesh.vertices.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    fail(path, "too many vertices for int triangle indices");
  }
  mesh.triangles = triangulate_faces(path, content, mesh.vertices.size());
  return mesh;
}

}  // namespace vbnoise::io::detail
