// OFF reader (ASCII): the keyword OFF with the optional prefixes ST, C and N ("NOFF": a normal
// after each vertex position; colours and texture coordinates are read past), the counts
// "vertices faces [edges]" (on the keyword line or the next), one vertex per line, then one face
// per line "n i0 ... i(n-1) [colour]". Polygons become triangle fans. '#' starts a comment.
// Not supported: binary OFF, 4OFF (4D) and nOFF (arbitrary dimension).
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <limits>
#include <vector>

#include "formats.hpp"

namespace vbnoise::io::detail {
namespace {

struct OffKeyword {
  bool has_normals = false;
};

/// Splits on blanks, dropping a trailing '#' comment.
void split_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
  split_blanks(line.substr(0, line.find('#')), tokens);
}

class OffReader {
 public:
  OffReader(const std::filesystem::path& path, std::string_view bytes)
      : path_(path), lines_(bytes) {}

  /// Reads the keyword, the counts and the vertices.
  PointCloud read_vertices() {
    if (!next_tokens()) fail(path_, "not an OFF file (empty)");
    const OffKeyword keyword = parse_keyword(tokens_[0]);
    tokens_.erase(tokens_.begin());
    if (tokens_.empty() && !next_tokens()) fail(path_, "missing the counts line");
    parse_counts();
    PointCloud cloud;
    const std::size_t reserve = std::min<std::size_t>(vertex_count_, lines_.remaining() / 6 + 1);
    cloud.positions.reserve(reserve);
    for (std::size_t v = 0; v < vertex_count_; ++v) {
      if (!next_tokens()) {
        fail(path_, fmt::format("truncated: expected {} vertices, found {}", vertex_count_, v));
      }
      read_vertex(v, keyword, cloud);
    }
    check_positions(path_, cloud, "vertex");
    return cloud;
  }

  /// Reads the faces after read_vertices(), splitting polygons into fans.
  std::vector<std::array<int, 3>> read_faces() {
    std::vector<std::array<int, 3>> triangles;
    triangles.reserve(std::min<std::size_t>(face_count_, lines_.remaining() / 6 + 1));
    for (std::size_t f = 0; f < face_count_; ++f) {
      if (!next_tokens()) {
        fail(path_, fmt::format("truncated: expected {} faces, found {}", face_count_, f));
      }
      read_face(f, triangles);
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

  OffKeyword parse_keyword(std::string_view word) const {
    if (!word.ends_with("OFF")) fail(path_, "not an OFF file (missing the OFF keyword)");
    std::string_view prefix = word.substr(0, word.size() - 3);
    OffKeyword keyword;
    if (prefix.starts_with("ST")) prefix.remove_prefix(2);
    if (prefix.starts_with("C")) prefix.remove_prefix(1);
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
    if (tokens_[0] == "BINARY") fail(path_, "binary OFF is not supported");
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

  void read_vertex(std::size_t v, const OffKeyword& keyword, PointCloud& cloud) const {
    const std::size_t needed = keyword.has_normals ? 6 : 3;
    if (tokens_.size() < needed) {
      fail_line(
          fmt::format("expected {} values at vertex {}, found {}", needed, v, tokens_.size()));
    }
    cloud.positions.emplace_back(number(0), number(1), number(2));
    if (keyword.has_normals) cloud.normals.emplace_back(number(3), number(4), number(5));
  }

  void read_face(std::size_t f, std::vector<std::array<int, 3>>& triangles) const {
    const std::size_t size = parse_count(tokens_[0], "face size");
    if (size < 3) fail_line(fmt::format("face {} has {} vertices, at least 3 needed", f, size));
    if (tokens_.size() < size + 1) {
      fail_line(fmt::format("face {} lists {} of its {} vertices", f, tokens_.size() - 1, size));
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
    for (std::size_t c = 1; c + 1 < size; ++c) {
      triangles.push_back({corners_[0], corners_[c], corners_[c + 1]});
    }
  }

  const std::filesystem::path& path_;
  LineCursor lines_;
  std::vector<std::string_view> tokens_;
  mutable std::vector<int> corners_;
  std::size_t vertex_count_ = 0;
  std::size_t face_count_ = 0;
};

}  // namespace

PointCloud read_off_point_cloud(const std::filesystem::path& path, std::string_view bytes) {
  return OffReader(path, bytes).read_vertices();
}

TriangleMesh read_off_mesh(const std::filesystem::path& path, std::string_view bytes) {
  OffReader reader(path, bytes);
  TriangleMesh mesh;
  mesh.vertices = reader.read_vertices();
  mesh.triangles = reader.read_faces();
  return mesh;
}

}  // namespace vbnoise::io::detail
