// Reading and writing point sets and meshes: PLY, OFF, LAS, PCD, XYZ-style text.
// The PLY and LAS readers are the project's own (no Debian package reads them).
#pragma once

#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

#include "vbnoise/point_cloud.hpp"

namespace vbnoise::io {

/// Thrown for unreadable, malformed or unsupported input and for failed writes. what() is one
/// line that names the file and the problem, e.g. "bunny.ply: truncated binary body at vertex 17".
/// error_number() is the errno of the system call that failed (ENOENT for a missing file, EACCES,
/// EISDIR, ENOSPC ...), or 0 when the file's content is at fault. path() is the file named first
/// in what(), where the thrower knows it (every reader and writer does), else empty.
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& message, int error_number = 0,
                   std::filesystem::path path = {})
      : std::runtime_error(message), error_number_(error_number), path_(std::move(path)) {}
  int error_number() const noexcept { return error_number_; }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  int error_number_ = 0;
  std::filesystem::path path_;
};

/// What a reader is told beyond the file itself. The default reads every format as below.
struct ReadOptions {
  /// The names of a text file's columns, as a header line would give them ("x y z intensity",
  /// "x,y,z,r,g,b,nx,ny,nz"), for a file with none (or in place of its own: a header line of the
  /// file is still skipped, comments are not read as one). They map the columns as a header
  /// does, and must name every value of a line and x, y and z (or, with every column named, the
  /// normals or colours, the first three columns then being x y z). Empty: the file's header or
  /// its column count decides. Only a text file takes it (a .conf scan set passes it to its
  /// scans); for another format it is an error.
  std::string columns;
};

/// Reads a point set; the format follows the extension (case-insensitive):
///   .ply                          PLY 1.0, ascii / binary_little_endian / binary_big_endian.
///                                 The `vertex` element: x, y, z; nx, ny, nz as normals when all
///                                 three exist; every other scalar property as a ScalarField (in
///                                 file order, values as double). List properties and other
///                                 elements are read past. `comment` and `obj_info` lines go to
///                                 PointCloud::comments.
///   .xyz .txt .csv .pts .pwn .asc text, "x y z" or "x y z nx ny nz" per line, separated by
///                                 blanks and/or commas, or semicolons with decimal commas
///                                 (src/io/text.cpp says which); every data line has the same
///                                 count, 3 or 6. Blank lines and lines starting with '#' or
///                                 '//' are comments; a first line with one integer is the point
///                                 count (checked). The first non-comment line is skipped when none
///                                 of its values is a number (a CSV header such as "x,y,z"). A
///                                 header naming x, y and z (that line, or a "//" or "#" comment
///                                 before the data with as many names as columns) maps the
///                                 columns by name, any number in any order: nx ny nz normals,
///                                 r g b / red green blue colours (uchar when 0-255 integers),
///                                 any other name a float64 ScalarField. A UTF-8 BOM is skipped.
///                                 ReadOptions::columns names the columns in place of a header
///                                 (of any text extension, .xyzn and .xyzrgb included).
///   .xyzn .xyzrgb .pts            Open3D's text formats as Open3D writes them: .xyzn is
///                                 x y z nx ny nz; .xyzrgb is x y z r g b with colours in [0, 1]
///                                 (kept as uchar red, green, blue: round(255 c)); .pts may start
///                                 with a point-count line (checked) and has x y z, x y z i,
///                                 x y z nx ny nz, or x y z i r g b (uchar colours): intensity,
///                                 red, green, blue become ScalarFields.
///   .off                          OFF / NOFF (normals) / COFF / STOFF vertices (faces ignored)
///   .las                          LAS 1.0-1.4, uncompressed point formats 0-10: x, y, z after
///                                 scale/offset, plus every field of the record as a ScalarField
///                                 (intensity, return_number, number_of_returns, classification,
///                                 then flags, scan angle, user_data, point_source_id, gps_time,
///                                 red, green, blue, nir) and every extra byte an Extra Bytes VLR
///                                 names, but nx, ny, nz, which are the normals when all three
///                                 exist (write_las names them so); `las` keeps the file's bytes
///                                 for write_las. LAZ is refused.
///   .pcd                          PCD (Point Cloud Library) 0.5-0.7, DATA ascii / binary /
///                                 binary_compressed (LZF); types I U F of 1-8 bytes. x, y, z;
///                                 normal_x, normal_y, normal_z as normals when all three exist;
///                                 every other single-valued field as a ScalarField. Fields with
///                                 COUNT > 1, `_` padding and packed rgb / rgba are skipped.
///                                 NaN points of organized clouds are errors (remove them first).
///   .conf                         a Stanford scan set: every `bmesh` scan, read by this function
///                                 and placed in the common frame (io/scan_configuration.hpp);
///                                 the scans are read in parallel in the caller's task arena
/// Coordinates must be finite: a NaN or Inf coordinate is an error that names the point (normals
/// and scalars are passed through as read). Zero points, an empty file, a missing file or an
/// unknown extension are errors too.
PointCloud read_point_cloud(const std::filesystem::path& path, const ReadOptions& options = {});

/// Throws the IoError that read_point_cloud(path, options) gives for options that `path`'s format
/// does not take (columns for a PLY), or for its extension, without reading the file: to check,
/// before a stream or a long computation, what the read would refuse.
void check_read_options(const std::filesystem::path& path, const ReadOptions& options);

/// Whether `path`'s format takes ReadOptions::columns: a text file, or a scan set (for its
/// scans). True also for a path whose format is not known (no or an unknown extension, a
/// folder): the read then says what is wrong with it. Nothing is read.
bool takes_columns(const std::filesystem::path& path);

/// Whether read_mesh has faces to read in `path`: an .off file, or a .ply whose header declares a
/// face element (as the PLY reader splits its lines). Only the header is read, as the stream
/// reader reads it (up to 64 MiB); a header the PLY reader refuses, or none, or a file that is
/// not regular, is false (the reader then says what is wrong).
bool declares_faces(const std::filesystem::path& path);

/// The auxiliary file that holds the waveform packets of the LAS file `las` when its header says
/// they are external (LAS 1.3+, global encoding bit 2): the file of the same base name with the
/// extension .wdp (.WDP when only that exists), whether or not it exists. Empty for a file that
/// is no regular LAS 1.3+ file (a FIFO is not opened) or whose packets are not external.
std::filesystem::path external_waveforms(const std::filesystem::path& las);

/// Reads a triangle mesh from .ply (vertex element, and a face element with a vertex_indices or
/// vertex_index list) or .off. Polygons become triangle fans (0, i, i+1); an index out of range,
/// a face of fewer than three corners or a PLY without a face element is an error.
TriangleMesh read_mesh(const std::filesystem::path& path);

/// Writes binary little-endian PLY in point order: x, y, z as double, nx, ny, nz when present
/// (double with cloud.double_normals, else float), then every scalar field in its ScalarType (char
/// ... double); the header holds "comment written by vbnoise", then cloud.comments (a PLY input's,
/// which a reader keeps). The file is written to a temporary in the same folder and renamed, so a
/// failure never leaves a partial output. Refused (IoError, nothing written): normals or a scalar
/// field whose size differs from the point count, a non-finite coordinate, a scalar name that is
/// empty, has blanks, repeats or is one of x y z nx ny nz, a comment line that is no "comment" or
/// "obj_info" line or holds a line end. (write_las has no place for comments: a LAS output drops
/// them.)
void write_ply(const std::filesystem::path& path, const PointCloud& cloud);

/// Writes LAS 1.4 (uncompressed), atomically like write_ply. A cloud read from LAS (`cloud.las`
/// set, same point count) keeps its point data record format, every record byte for byte, its
/// header's file source ID, global encoding, GUID, system identifier, scale and offset, its VLRs
/// (CRS included) and EVLRs; its Extra Bytes VLR is rewritten with the input's descriptors
/// first (undocumented trailing bytes get a data_type 0 descriptor). Every scalar of `cloud`
/// that is not already a field of those records (by name) is appended to each record as an
/// extra-bytes dimension of its ScalarType, named after the field, with its description. Any
/// other cloud becomes point format 6 (7 with red/green/blue, 8 with nir too): scalars named as
/// LAS fields (intensity, return_number, classification, gps_time, ...) fill them, the others
/// become extra bytes, and so do normals (nx, ny, nz, float or with cloud.double_normals double);
/// coordinates are stored at a power-of-ten scale, offset at the box centre. Refused: no points, a
/// non-finite coordinate, a scalar of the wrong size, an extra bytes name longer than 32
/// characters, records over 65535 bytes.
void write_las(const std::filesystem::path& path, const PointCloud& cloud);

/// Throws the IoError that write_las(path, cloud) would throw for the cloud itself (its shape, the
/// names, a value that its LAS field cannot hold), without writing anything: to find, before a
/// long computation, what would refuse its output. Scalars added afterwards are not checked.
void check_las(const std::filesystem::path& path, const PointCloud& cloud);

/// write_ply or write_las, by the extension (.ply, .las; case-insensitive); others: IoError.
void write_point_cloud(const std::filesystem::path& path, const PointCloud& cloud);

/// Writes `parts` one after the other to a fresh temporary file beside `path` (created
/// exclusively, mode from the umask) and renames it over `path`: readers never see half a file,
/// and on any failure the temporary is removed and IoError names `path` and the reason. A
/// symbolic link is written through (the file it names is replaced or, for a dangling link,
/// created; the link kept); an existing device or FIFO (/dev/null, /dev/stdout) is written in
/// place, not replaced.
void write_file_atomically(const std::filesystem::path& path,
                           std::initializer_list<std::string_view> parts);

/// Checks, before a long computation, that write_file_atomically(path, ...) can create its
/// temporary: the folder exists, is a folder, and takes a new file (one is created and removed);
/// for a device or FIFO, that it is writable.
/// Throws IoError naming `path` and the folder otherwise. A full disk is found only when writing.
void check_writable(const std::filesystem::path& path);

/// Whether write_file_atomically writes `path` in place, with no temporary: an existing device
/// or FIFO, or a symbolic link to one.
bool written_in_place(const std::filesystem::path& path);

}  // namespace vbnoise::io
