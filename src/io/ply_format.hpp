// Private to the PLY reader, the PLY writer and the point stream: the header model, the decoding
// of one binary scalar, which vertex properties become positions, normals and scalars, and the
// record layout that write_ply writes.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "formats.hpp"
#include "vbnoise/point_cloud.hpp"

namespace vbnoise::io::detail {

// ---- reading (ply.cpp)

// In the order of ScalarType, so that one converts to the other.
enum class PlyType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };
static_assert(static_cast<int>(PlyType::Float64) == static_cast<int>(ScalarType::float64));

inline std::size_t ply_type_size(PlyType type) {
  constexpr std::array<std::size_t, 8> kSizes = {1, 1, 2, 2, 4, 4, 4, 8};
  return kSizes[static_cast<std::size_t>(type)];
}

struct PlyProperty {
  std::string name;                     // as in the header
  PlyType type = PlyType::Float32;      // the item type for a list
  bool is_list = false;                 // "property list COUNT_TYPE ITEM_TYPE NAME"
  PlyType count_type = PlyType::UInt8;  // a list's count type
};

struct PlyElement {
  std::string name;                     // "vertex", "face", ...
  std::uint64_t count = 0;              // instances declared by the header
  std::vector<PlyProperty> properties;  // in file order

  bool has_lists() const {
    return std::any_of(properties.begin(), properties.end(),
                       [](const PlyProperty& p) { return p.is_list; });
  }
  /// Bytes of one binary instance, counting only the count of each list.
  std::size_t min_binary_size() const {
    std::size_t size = 0;
    for (const PlyProperty& p : properties)
      size += ply_type_size(p.is_list ? p.count_type : p.type);
    return size;
  }
  int find(std::string_view property_name) const {
    for (std::size_t i = 0; i < properties.size(); ++i) {
      if (properties[i].name == property_name) return static_cast<int>(i);
    }
    return -1;
  }
};

enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;  // body encoding
  std::vector<PlyElement> elements;     // in file order
  std::size_t body_offset = 0;          // first byte after the end_header line
  std::size_t header_line_count = 0;    // lines up to and including end_header
  std::vector<std::string> comments;    // the comment and obj_info lines, whole, without the
                                        // line end (a CR of CRLF dropped, other control
                                        // characters but tabs made blanks)
};

/// Parses the header at the start of `bytes` (which may end anywhere after end_header).
/// Throws "not a PLY file", "header line N: ...", "missing end_header".
PlyHeader parse_ply_header(const std::filesystem::path& path, std::string_view bytes);

/// A regular file's first bytes through its end_header line, read in blocks up to 64 MiB (all of
/// them when there is none, or only the first block when it holds no "ply" line: the parser
/// then says what is wrong), as the stream reader reads them. Throws IoError for a file that
/// cannot be opened or is not regular.
std::string read_ply_header(const std::filesystem::path& path);

/// The value of one binary scalar of `type` at `bytes`; `swap`: the file's byte order is not
/// the machine's.
double decode_ply_scalar(const char* bytes, PlyType type, bool swap);

/// The element named `name`, or -1.
int find_ply_element(const PlyHeader& header, std::string_view name);

/// Throws unless the vertex element has scalar x, y and z properties.
void require_ply_coordinates(const std::filesystem::path& path, const PlyElement& vertex);

/// Refuses element counts that the `body_size` bytes after the header cannot hold (the messages
/// name the instance where the data ends: "truncated binary body at vertex 17 ...").
void check_ply_counts_fit(const std::filesystem::path& path, const PlyHeader& header,
                          std::size_t body_size);

/// What read_point_cloud makes of the vertex properties (by property index).
struct PlyVertexFields {
  std::array<int, 3> position{};  // x, y, z
  std::array<int, 3> normal{-1, -1,
                            -1};  // nx ny nz (or normal_x ...) when all are scalars, else -1
  std::vector<int> scalars;       // every other scalar property, in file order
};
PlyVertexFields ply_vertex_fields(const PlyElement& vertex);

// ---- writing (ply_writer.cpp)

/// The vertex record write_ply writes (binary little-endian): x, y, z as double, nx, ny, nz when
/// `normals` (double or float), then every scalar in its type.
struct PlyRecordLayout {
  bool normals = false;               // nx ny nz follow x y z
  bool double_normals = false;        // as double, else float
  std::vector<FieldInfo> scalars;     // then these, in order (descriptions unused)
  std::vector<std::string> comments;  // the input's comment and obj_info lines, after ours
};

/// Throws "cannot write: ..." when a comment line holds a line end or does not start with
/// "comment" or "obj_info" and a blank (PointCloud::comments of a caller's own making).
void check_ply_comments(const std::filesystem::path& path,
                        const std::vector<std::string>& comments);

/// Throws "cannot write: ..." for the first scalar whose name is empty, has blanks, is one of
/// x y z (and nx ny nz when `normals` are written) or repeats an earlier scalar's.
void check_ply_scalar_names(const std::filesystem::path& path,
                            const std::vector<FieldInfo>& scalars, bool normals);

/// The header of a file of `count` records of `layout`.
std::string ply_header(const PlyRecordLayout& layout, std::uint64_t count);

/// Bytes of one record of `layout`.
std::size_t ply_record_size(const PlyRecordLayout& layout);

/// Writes one record at `out` (`normal` is ignored without normals; `scalars` holds one value
/// per layout scalar; integers are rounded and clamped, NaN becomes 0) and returns its end.
char* encode_ply_record(char* out, const PlyRecordLayout& layout, const Eigen::Vector3d& position,
                        const Eigen::Vector3d& normal, const double* scalars);

}  // namespace vbnoise::io::detail
