// OFF reader (ASCII, Geomview's [ST][C][N]OFF): the keyword, the counts "vertices faces [edges]"
// (on the keyword line or the next ones), one vertex per line "x y z [nx ny nz] [colour] [s t]",
// then one face per line "n i0 ... i(n-1) [colour]". '#' starts a comment; a UTF-8 byte order mark
// first is skipped. Polygons become triangle fans.
// - N: the normals. C: the vertex colour, 3 or 4 values (the first vertex sets how many), kept as
//   uchar red, green, blue [alpha]: as floats in [0, 1] (Geomview) when every value of the file
//   lies there, else as 0-255 (MeshLab's integers). ST: texture coordinates, read past.
// - Faces are checked for point reads too, and nothing may follow the last one: a vertex count
//   one too high had read the first face line as a point, silently, and one too low had dropped
//   the last vertex.
// ModelNet's "OFF490 518 0", the counts glued to the keyword, is read as "OFF 490 518 0".
// Not supported: binary OFF, 4OFF (4D) and nOFF (arbitrary dimension).
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

struct OffKeyword {
  bool has_texture = false;  // ST: s t after the colour
  bool has_colours = false;  // C
  bool has_normals = false;  // N
};

constexpr std::array<const char*, 4> kChannels = {"red", "green", "blue", "alpha"};

/// Splits on blanks, dropping a trailing '#' comment.
void split_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  split_blanks(line.substr(0, line.find('#')), tokens);
}

class OffReader {
 public:
  OffReader(const std::filesystem::path& path, std::string_view bytes)
      : path_(path), lines_(bytes, bytes.starts_with("\xEF\xBB\xBF") ? 3 : 0) {}

  /// Reads the keyword, the counts and the vertices.
  PointCloud read_vertices() {
    if (!next_tokens()) fail(path_, "not an OFF file (empty)");
    split_glued_counts();
    const OffKeyword keyword = parse_keyword(tokens_[0]);
    tokens_.erase(tokens_.begin());
    gather_counts();
    parse_counts();
    PointCloud cloud;
    const std::size_t reserve = std::min<std::size_t>(vertex_count_, lines_.remaining() / 6 + 1);
    cloud.positions.reserve(reserve);
    if (keyword.has_colours) colours_.reserve(reserve);
    for (std::size_t v = 0; v < vertex_count_; ++v) {
      if (!next_tokens()) {
        fail(path_, fmt::format("truncated: expected {} vertices, found {}{}", vertex_count_, v,
                                too_many_vertices_hint(v, 0)));
      }
      read_vertex(v, keyword, cloud);
    }
    check_positions(path_, cloud, "vertex");
    add_colours(cloud);
    cloud.double_normals = keyword.has_normals;  // decimal, kept as parsed (as text's)
    return cloud;
  }

  /// Reads the faces after read_vertices(), splitting polygons into fans (or, with `keep`
  /// false, only checking them), then checks that nothing follows.
  std::vector<std::array<int, 3>> read_faces(bool keep = true) {
    std::vector<std::array<int, 3>> triangles;
    if (keep) triangles.reserve(std::min<std::size_t>(face_count_, lines_.remaining() / 6 + 1));
    for (std::size_t f = 0; f < face_count_; ++f) {
      if (!next_tokens()) {
        fail(path_, fmt::format("truncated: expected {} faces, found {}{}", face_count_, f,
                                too_many_vertices_hint(vertex_count_, face_count_ - f)));
      }
      read_face(f, keep ? &triangles : nullptr);
    }
    if (next_tokens()) {
      fail_line(
          fmt::format("data after the last of the {} faces that the counts declare (do they "
                      "declare too few?)",
                      face_count_));
    }
    return triangles;
  }

 private:
  [[noreturn]] void fail_line(const std::string& message) const {
    fail(path_, fmt::format("line {}: {}", lines_.line_number(), message));
  }

  /// The next line holding tokens (comments and blank lines skipped); false at the end.
  bool next_tokens() {
    std::string_view line;
    while (lines_.next(line)) {
      split_tokens(line, tokens_);
      if (!tokens_.empty()) return true;
    }
    return false;
  }

  /// Splits a first token "OFF490" into "OFF" and "490": ModelNet's files glue the vertex
  /// count to the keyword (trimesh and meshio read them; the keyword had been called missing).
  void split_glued_counts() {
    const std::string_view word = tokens_[0];
    const std::size_t end = word.find("OFF");
    if (end == std::string_view::npos || end + 3 == word.size()) return;
    if (word[end + 3] < '0' || word[end + 3] > '9') return;
    tokens_[0] = word.substr(0, end + 3);
    tokens_.insert(tokens_.begin() + 1, word.substr(end + 3));
  }

  /// Leaves the counts in tokens_. They may continue on the next lines until the vertex and
  /// face counts are both there ("OFF3" then "1 0", as Geomview's token reader takes them); the
  /// edge count only on the face count's line, since a vertex line follows.
  void gather_counts() {
    if (!tokens_.empty() && tokens_[0] == "BINARY") fail(path_, "binary OFF is not supported");
    std::vector<std::string_view> counts(tokens_.begin(), tokens_.end());
    while (counts.size() < 2) {
      if (!next_tokens())
        fail(path_, counts.empty() ? "missing the counts line" : "missing the face count");
      counts.insert(counts.end(), tokens_.begin(), tokens_.end());
    }
    tokens_ = std::move(counts);
  }

  OffKeyword parse_keyword(std::string_view word) const {
    if (!word.ends_with("OFF")) fail(path_, "not an OFF file (missing the OFF keyword)");
    std::string_view prefix = word.substr(0, word.size() - 3);
    OffKeyword keyword;
    if (prefix.starts_with("ST")) {
      prefix.remove_prefix(2);
      keyword.has_texture = true;
    }
    if (prefix.starts_with("C")) {
      prefix.remove_prefix(1);
      keyword.has_colours = true;
    }
    if (prefix.starts_with("N")) {
      prefix.remove_prefix(1);
      keyword.has_normals = true;
    }
    if (!prefix.empty()) {
      fail(path_, fmt::format("unsupported OFF variant {} (OFF, NOFF, COFF, STOFF and their "
                              "combinations are)",
                              quote_token(word)));
    }
    return keyword;
  }

  long long parse_integer(std::string_view token, const char* what) const {
    long long value = 0;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (error != std::errc() || end != token.data() + token.size()) {
      fail_line(fmt::format("bad {} {}", what, quote_token(token)));
    }
    return value;
  }

  std::size_t parse_count(std::string_view token, const char* what) const {
    const long long value = parse_integer(token, what);
    if (value < 0) fail_line(fmt::format("negative {} {}", what, value));
    return static_cast<std::size_t>(value);
  }

  void parse_counts() {
    if (tokens_.size() < 2 || tokens_.size() > 3) {
      fail_line("expected the counts 'vertices faces [edges]'");
    }
    vertex_count_ = parse_count(tokens_[0], "vertex count");
    face_count_ = parse_count(tokens_[1], "face count");
    check_counts_fit();
    if (vertex_count_ > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
      fail_line("too many vertices");
    }
  }

  /// Refuses counts that the rest of the file cannot hold before anything is allocated: every
  /// vertex and face is at least a line of one value, 2 bytes (the last may lack its '\n').
  void check_counts_fit() const {
    const std::size_t lines = (lines_.remaining() + 1) / 2;
    if (vertex_count_ > lines || face_count_ > lines - vertex_count_) {
      fail_line(
          fmt::format("truncated: the counts declare {} vertices and {} faces, the {} bytes "
                      "after them hold at most {} lines",
                      vertex_count_, face_count_, lines_.remaining(), lines));
    }
  }

  double number(std::size_t index) const {
    double value;
    if (!parse_double(tokens_[index], value)) {
      fail_line(fmt::format("non-number {}", quote_token(tokens_[index])));
    }
    return value;
  }

  /// Whether the current line reads as a face of this file: "n i1 ... in", n >= 3, the indices
  /// within the vertex count.
  bool looks_like_face() const {
    long long size = 0;
    const auto integer = [](std::string_view token, long long& value) {
      const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
      return error == std::errc() && end == token.data() + token.size();
    };
    if (!integer(tokens_[0], size) || size < 3 || tokens_.size() - 1 < std::size_t(size)) {
      return false;
    }
    for (std::size_t c = 1; c <= std::size_t(size); ++c) {
      long long index = 0;
      if (!integer(tokens_[c], index) || index < 0 || std::size_t(index) >= vertex_count_) {
        return false;
      }
    }
    return true;
  }

  /// Where the counts declare too many vertices, the last vertex lines are the first faces:
  /// errors then say so. Empty unless the `read` vertex lines read so far end in a run of
  /// face-like lines that does not start at the first vertex (integer vertices can look like
  /// faces) and could hold the `missing` faces.
  std::string too_many_vertices_hint(std::size_t read, std::size_t missing) const {
    if (!face_run_ || face_run_->vertex == 0 || read - face_run_->vertex < missing) return "";
    return fmt::format(
        " (from vertex {} on line {}, the vertices read as faces: do the counts "
        "declare too many vertices?)",
        face_run_->vertex, face_run_->line);
  }

  void read_vertex(std::size_t v, const OffKeyword& keyword, PointCloud& cloud) {
    if (!looks_like_face()) {
      face_run_.reset();
    } else if (!face_run_) {
      face_run_ = FaceRun{v, lines_.line_number()};
    }
    const std::size_t needed = keyword.has_normals ? 6 : 3;
    if (tokens_.size() < needed) {
      fail_line(fmt::format("expected {} values at vertex {}, found {}{}", needed, v,
                            tokens_.size(), too_many_vertices_hint(v + 1, 0)));
    }
    cloud.positions.emplace_back(number(0), number(1), number(2));
    if (keyword.has_normals) cloud.normals.emplace_back(number(3), number(4), number(5));
    if (keyword.has_colours) read_colour(v, needed, keyword.has_texture);
  }

  /// The vertex colour after the position (and normal) that start at `first`.
  void read_colour(std::size_t v, std::size_t first, bool has_texture) {
    const std::size_t texture = has_texture ? 2 : 0;
    const std::size_t count = tokens_.size() - std::min(tokens_.size(), first + texture);
    if (channels_ == 0 && (count == 3 || count == 4)) channels_ = count;
    if (count != channels_ || channels_ == 0) {
      fail_line(fmt::format("expected {} colour values at vertex {} ({}COFF), found {}{}",
                            channels_ == 0 ? "3 or 4" : std::to_string(channels_), v,
                            has_texture ? "ST" : "", count, too_many_vertices_hint(v + 1, 0)));
    }
    std::array<double, 4> colour{0, 0, 0, 0};
    for (std::size_t c = 0; c < count; ++c) {
      colour[c] = number(first + c);
      if (!(colour[c] >= 0.0 && colour[c] <= 255.0)) {
        fail_line(fmt::format("colour value {} at vertex {} is outside [0, 1] and 0-255",
                              quote_token(tokens_[first + c]), v));
      }
      unit_colours_ = unit_colours_ && colour[c] <= 1.0;
    }
    colours_.push_back(colour);
  }

  /// The vertex colours as uchar scalars, scaled from [0, 1] when every value lies there.
  void add_colours(PointCloud& cloud) const {
    if (colours_.empty()) return;
    const double scale = unit_colours_ ? 255.0 : 1.0;
    for (std::size_t c = 0; c < channels_; ++c) {
      ScalarField field{kChannels[c], {}, ScalarType::uint8};
      field.values.reserve(colours_.size());
      for (const auto& colour : colours_) field.values.push_back(std::round(colour[c] * scale));
      cloud.scalars.push_back(std::move(field));
    }
  }

  void read_face(std::size_t f, std::vector<std::array<int, 3>>* triangles) const {
    // The first face line is where a vertex count that is too low shows: a vertex read as a face.
    const char* hint = f == 0 ? " (do the counts declare too few vertices?)" : "";
    std::size_t size = 0;
    const auto [end, error] =
        std::from_chars(tokens_[0].data(), tokens_[0].data() + tokens_[0].size(), size);
    if (error != std::errc() || end != tokens_[0].data() + tokens_[0].size()) {
      fail_line(fmt::format("bad face size {}{}", quote_token(tokens_[0]), hint));
    }
    if (size < 3) {
      fail_line(fmt::format("face {} has {} vertices, at least 3 needed{}", f, size, hint));
    }
    if (tokens_.size() - 1 < size) {  // not size + 1: a face size of 2^64 - 1 wrapped to 0
      fail_line(
          fmt::format("face {} lists {} of its {} vertices{}", f, tokens_.size() - 1, size, hint));
    }
    corners_.resize(size);
    for (std::size_t c = 0; c < size; ++c) {
      const long long index = parse_integer(tokens_[c + 1], "vertex index");
      if (index < 0 || static_cast<std::size_t>(index) >= vertex_count_) {
        fail_line(fmt::format("face {}: vertex index {} out of range ({} vertices)", f, index,
                              vertex_count_));
      }
      corners_[c] = static_cast<int>(index);
    }
    if (triangles == nullptr) return;
    for (std::size_t c = 1; c + 1 < size; ++c) {
      triangles->push_back({corners_[0], corners_[c], corners_[c + 1]});
    }
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  std::vector<std::string_view> tokens_;
  mutable std::vector<int> corners_;
  std::size_t vertex_count_ = 0;
  std::size_t face_count_ = 0;
  std::vector<std::array<double, 4>> colours_;  // C: per vertex, channels_ of them used
  std::size_t channels_ = 0;                    // 3 or 4, from the first vertex
  struct FaceRun {
    std::size_t vertex, line;
  };
  std::optional<FaceRun> face_run_;  // the face-like vertex lines that end those read so far
  bool unit_colours_ = true;         // every colour value so far in [0, 1]
};

}  // namespace

PointCloud read_off_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  OffReader reader(path, bytes);
  PointCloud cloud = reader.read_vertices();
  reader.read_faces(false);  // one verdict per file, whether it is read as points or a mesh
  return cloud;
}

TriangleMesh read_off_mesh(const std::filesystem::path& path, std::string_view bytes) {
  OffReader reader(path, bytes);
  TriangleMesh mesh;
  mesh.vertices = reader.read_vertices();
  mesh.triangles = reader.read_faces();
  return mesh;
}

}  // namespace vbnoise::io::detail
