// Streamed reading of binary PLY and uncompressed LAS, point range by point range, and the
// streamed writing of what `vbnoise estimate` writes: for inputs too large to read whole, and for
// MPI ranks that read their points by byte ranges and write their output records at fixed
// offsets. The bytes are those of read_point_cloud + estimate_output + write_ply / write_las.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vbnoise/io/point_io.hpp"
#include "vbnoise/point_cloud.hpp"

namespace vbnoise::io {

class PointStream;
namespace detail {
struct StreamSource;
struct StreamEncoder;
std::shared_ptr<const StreamSource> source_of(const PointStream& stream);
}  // namespace detail

/// A binary PLY (binary_little_endian / binary_big_endian, a vertex element of fixed-size
/// scalar properties only, after elements of fixed size only) or uncompressed LAS 1.0-1.4 file,
/// opened for reading its points in ranges, by byte offsets, without reading the file whole.
/// Memory: the header (LAS: and its VLRs). Copies share the open file; every const member may be
/// called from several threads at once (reads use pread).
class PointStream {
 public:
  /// Reads and checks the header, and that the file holds every record. IoError naming `path`
  /// when the file is not streamable, with the reason: an ascii PLY, a list property in or an
  /// element of varying size before the vertex element, LAZ, another format (read those with
  /// read_point_cloud), or any error read_point_cloud gives for the header.
  explicit PointStream(const std::filesystem::path& path);
  /// True when the constructor would succeed (it reads the header only).
  static bool streamable(const std::filesystem::path& path);

  const std::filesystem::path& path() const;
  /// Points in the file.
  std::uint64_t size() const;
  /// True when read() gives normals (PLY nx, ny, nz; LAS extra bytes nx, ny, nz).
  bool has_normals() const;
  /// Byte offset of point i's record in the file.
  std::uint64_t record_offset(std::uint64_t i) const;
  /// Bytes of one record.
  std::size_t record_size() const;
  /// The scalar fields read_point_cloud gives, in its order, with their types; values empty.
  std::vector<ScalarField> scalar_fields() const;
  /// The index in scalar_fields() of the field named `name`, or -1 when there is none.
  int field_index(std::string_view name) const;

  /// Points [begin, begin + count): positions exactly as read_point_cloud gives them (the same
  /// doubles, bit for bit), normals when has_normals() (else `normals` is emptied). IoError
  /// naming the point for a truncated file or a non-finite coordinate; std::out_of_range past
  /// size().
  void read(std::uint64_t begin, std::size_t count, std::vector<Eigen::Vector3d>& positions,
            std::vector<Eigen::Vector3d>& normals) const;
  /// The values of scalar_fields()[field] for points [begin, begin + count), as read_point_cloud
  /// gives them.
  void read_scalar(std::size_t field, std::uint64_t begin, std::size_t count,
                   std::vector<double>& values) const;
  /// The raw bytes of records [begin, begin + count), replacing `bytes`.
  void read_records(std::uint64_t begin, std::size_t count, std::string& bytes) const;

 private:
  std::shared_ptr<const detail::StreamSource> source_;  // the open file and its header
  friend std::shared_ptr<const detail::StreamSource> detail::source_of(const PointStream& stream);
};

/// What `vbnoise estimate` adds to the input's fields.
struct StreamOutputOptions {
  bool lattice = false;       // a lattice side per point (--method vb): scalar_lattice / lattice
  bool quality = false;       // PLY: sigma also as the vertex property `quality` (--quality)
  bool double_sigma = false;  // PLY: sigma (and quality) as double; estimate_output's bytes
                              // need sigma_needs_double of the input's bounds here
};

/// True when a cloud of bounds [lo, hi] spans more than 1e30 or less than 1e-20 (but more than
/// 0): the PLY output then writes sigma as double. A cloud scaled by 1e41 had read inf at every
/// point in the PLY (float ends at 3.4e38), while the summary and a LAS output were right; the
/// small end keeps the same margin from float's smallest normal value (1.2e-38).
bool sigma_needs_double(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

/// The cloud `vbnoise estimate IN -o OUT` writes (with write_las when OUT ends in .las, any
/// case, else write_ply), for `input` as read_point_cloud gives it. PLY: the input's positions,
/// normals and scalars but scalar_sigma, scalar_lattice and quality, then scalar_sigma (float;
/// double when sigma_needs_double of the input's bounds), scalar_lattice (float, when `lattice`
/// is not empty) and quality (sigma, as scalar_sigma, with `quality`). LAS: the input (its LAS
/// records kept) plus the extra bytes sigma (double) and lattice (float, when not empty).
PointCloud estimate_output(const PointCloud& input, std::span<const double> sigma,
                           std::span<const double> lattice, const std::filesystem::path& output,
                           bool quality);

/// Throws, writing nothing, what writing estimate_output(input, sigma, lattice, output, ...) to
/// a LAS `output` would throw for the input itself (the fields' names, a value that its LAS
/// field cannot hold, a field of the input's records that the new sigma cannot replace), so
/// that a long estimate fails at its start. PLY: the names write_ply would refuse.
void check_estimate_output(const PointCloud& input, const std::filesystem::path& output,
                           const StreamOutputOptions& options);

/// The bytes that write_ply / write_las write for estimate_output of a streamable input, split
/// so that the records can be made in any order and written at fixed offsets: `header`, then
/// `count` records of `record_size` bytes, then `trailer`.
struct StreamOutputLayout {
  std::string header;              // the bytes before the first record
  std::size_t record_size = 0;     // bytes of each output record
  std::uint64_t count = 0;         // records: the input's size()
  std::uint64_t trailer_size = 0;  // bytes after the last record (LAS: the input's EVLRs and
                                   // waveforms, copied from it by copy_trailer)
  std::uint64_t trailer_at = 0;    // where they start in the input
  std::shared_ptr<const detail::StreamEncoder> encoder;  // private to encode_records

  /// Byte offset of record i in the output file.
  std::uint64_t record_offset(std::uint64_t i) const { return header.size() + i * record_size; }
  /// Bytes of the whole output file.
  std::uint64_t file_size() const { return record_offset(count) + trailer_size; }
};

/// Calls `part` with the layout's trailer, in order, at most `chunk` bytes at a time, read from
/// the input (memory stays bounded however large its EVLRs). IoError naming the input when it
/// has shrunk since it was opened.
void copy_trailer(const StreamOutputLayout& layout,
                  const std::function<void(std::string_view)>& part,
                  std::size_t chunk = std::size_t{1} << 20);

/// The layout of `output` (.ply or .las, any case; else IoError) for `input`. A LAS output's
/// header holds the bounds and the counts per return of all points, so this reads the whole
/// input, `chunk` points at a time (twice for a PLY input, whose records are made anew); a PLY
/// output needs the header only. IoError naming `output` for what write_ply / write_las refuse
/// (field names, record sizes), naming the input for a truncated file or a non-finite coordinate.
/// The LAS creation date is today's, as write_las makes it.
StreamOutputLayout stream_output_layout(const PointStream& input,
                                        const std::filesystem::path& output,
                                        const StreamOutputOptions& options,
                                        std::size_t chunk = 1 << 16);

/// stream_output_layout where processes each hold a range of the input (vbnoise-mpi): a LAS
/// output's header holds the bounds and the counts per return of all records, so each process
/// tallies its own range [begin, end), and the tallies of every range, in range order, give
/// every process stream_output_layout's layout, byte for byte:
///   1. output_bounds_tally: the bounds of the range's positions (with a LAS input, also its
///      counts per return, which are the records written);
///   2. output_returns_tally, given every range's bounds tally: the counts per return of the
///      records made anew from an input that is not LAS (they depend on the plan, which depends
///      on the bounds), else empty;
///   3. stream_output_layout with every range's tallies of both rounds.
/// Tallies are opaque bytes, empty for a PLY output (nothing is read then). Each round reads
/// records [begin, end) only, `chunk` at a time. Errors as stream_output_layout's; also
/// std::invalid_argument for a range past the input or bytes that are no tally.
std::string output_bounds_tally(const PointStream& input, const std::filesystem::path& output,
                                const StreamOutputOptions& options, std::uint64_t begin,
                                std::uint64_t end, std::size_t chunk = 1 << 16);
std::string output_returns_tally(const PointStream& input, const std::filesystem::path& output,
                                 const StreamOutputOptions& options,
                                 std::span<const std::string> bounds, std::uint64_t begin,
                                 std::uint64_t end, std::size_t chunk = 1 << 16);
StreamOutputLayout stream_output_layout(const PointStream& input,
                                        const std::filesystem::path& output,
                                        const StreamOutputOptions& options,
                                        std::span<const std::string> bounds,
                                        std::span<const std::string> returns);

/// The output records of input records [begin, begin + n): `input_records` their raw bytes
/// (read_records), `sigma` n values, `lattice` n values when the layout's options have a
/// lattice (else empty). Replaces `out` with n * layout.record_size bytes. Thread-safe.
/// std::invalid_argument for sizes that do not match.
void encode_records(const StreamOutputLayout& layout, std::uint64_t begin,
                    std::string_view input_records, std::span<const double> sigma,
                    std::span<const double> lattice, std::string& out);

/// Gives the sigma (and, with a lattice, the lattice) values of points [begin, begin + count):
/// `sigma` and `lattice` come empty and must get `count` values each (lattice: only with one).
using StreamValues = std::function<void(std::uint64_t begin, std::size_t count,
                                        std::vector<double>& sigma, std::vector<double>& lattice)>;

/// Throws, without writing, the IoError that write_stream_output would throw for the input
/// itself: its field names and sizes, a value that its LAS field cannot hold (a PLY's
/// classification of 300), a field of a LAS input's records that the new sigma cannot replace.
/// For a long computation to fail at its start: for a LAS output of a non-LAS input it reads
/// the input three times, `chunk` points at a time (the bounds, the returns, the values);
/// anything else needs the header only.
void check_stream_output(const std::filesystem::path& output, const PointStream& input,
                         const StreamOutputOptions& options, std::size_t chunk = 1 << 16);

/// Writes `output` as write_ply / write_las would write estimate_output(read_point_cloud(input),
/// sigma, lattice, output, quality), byte for byte, atomically (a temporary beside `output`,
/// renamed), reading the input `chunk` points at a time and asking `values` for theirs, in
/// order. Memory: O(chunk).
void write_stream_output(const std::filesystem::path& output, const PointStream& input,
                         const StreamOutputOptions& options, const StreamValues& values,
                         std::size_t chunk = 1 << 16);

}  // namespace vbnoise::io
