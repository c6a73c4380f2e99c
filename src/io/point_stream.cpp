// Streamed reading of binary PLY and uncompressed LAS (point_stream.hpp): the header is parsed by
// the readers' own parsers, records are read with pread and decoded by the readers' own
// decoders, and output records are encoded by the writers' own per-record encoders, so that
// every byte equals the in-memory path's.
#include "vbnoise/io/point_stream.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "formats.hpp"
#include "las_format.hpp"
#include "ply_format.hpp"
#include "vbnoise/box.hpp"

namespace vbnoise::io {
namespace detail {

/// One binary PLY value of a record: where it is and its type.
struct PlyValueAt {
  std::size_t offset = 0;           // in the record
  PlyType type = PlyType::Float32;  // as declared
};

/// The open file and what its header says.
struct StreamSource {
  std::filesystem::path path;
  int fd = -1;                     // open for reading, closed by the destructor
  std::uint64_t file_size = 0;     // bytes, when opened
  bool las = false;                // LAS, else binary PLY
  std::uint64_t count = 0;         // points
  std::uint64_t data_offset = 0;   // first byte of the first record
  std::size_t record_size = 0;     // bytes per record
  std::vector<FieldInfo> scalars;  // as read_point_cloud names and types them
  bool normals = false;            // PLY nx, ny, nz; LAS extra bytes nx, ny, nz
  bool double_normals = false;     // one of them is stored as a double (PointCloud's)
  // PLY
  std::vector<std::string> comments;      // the comment and obj_info lines, as read_point_cloud
  bool swap = false;                      // the file's byte order is not the machine's
  std::array<PlyValueAt, 3> position{};   // x, y, z
  std::array<PlyValueAt, 3> normal{};     // nx, ny, nz when `normals`
  std::vector<PlyValueAt> scalar_values;  // one per scalar
  // LAS
  las::LasHeader header;                     // the public header block, parsed
  std::vector<las::FieldSpec> specs;         // one per scalar
  std::vector<las::FieldSpec> normal_specs;  // nx, ny, nz when `normals`
  std::string prefix;                        // the header block and the VLRs, verbatim

  StreamSource() = default;
  StreamSource(const StreamSource&) = delete;
  StreamSource& operator=(const StreamSource&) = delete;
  ~StreamSource() {
    if (fd >= 0) ::close(fd);
  }

  const char* point_word() const { return las ? "point" : "vertex"; }

  /// The position of point `index`, whose record is at `record`; IoError when not finite.
  Eigen::Vector3d position_of(const char* record, std::uint64_t index) const {
    Eigen::Vector3d p;
    if (las) {
      p = las::decode_position(std::string_view(record, record_size), header);
    } else {
      for (int axis = 0; axis < 3; ++axis) {
        p[axis] = decode_ply_scalar(record + position[axis].offset, position[axis].type, swap);
      }
    }
    if (!p.allFinite())
      fail(path, fmt::format("non-finite coordinate at {} {}", point_word(), index));
    return p;
  }

  Eigen::Vector3d normal_of(const char* record) const {
    Eigen::Vector3d n;
    for (int axis = 0; axis < 3; ++axis) {
      n[axis] = las ? las::decode_field(std::string_view(record, record_size), normal_specs[axis])
                    : decode_ply_scalar(record + normal[axis].offset, normal[axis].type, swap);
    }
    return n;
  }

  double scalar_of(const char* record, std::size_t field) const {
    if (las) return las::decode_field(std::string_view(record, record_size), specs[field]);
    return decode_ply_scalar(record + scalar_values[field].offset, scalar_values[field].type, swap);
  }

  /// Bytes [offset, offset + size) of the file, fewer at its end; IoError on a read error.
  std::size_t read_at(std::uint64_t offset, std::size_t size, char* out) const {
    std::size_t got = 0;
    while (got < size) {
      const ssize_t n = ::pread(fd, out + got, size - got, static_cast<off_t>(offset + got));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail_errno(path, "read error", errno);
      if (n == 0) break;
      got += static_cast<std::size_t>(n);
    }
    return got;
  }

  void check_range(std::uint64_t begin, std::size_t count_read) const {
    if (begin > count || count_read > count - begin) {
      throw std::out_of_range(fmt::format("{}: points [{}, {}) past the {} points", path.string(),
                                          begin, begin + count_read, count));
    }
  }

  void read_records(std::uint64_t begin, std::size_t n, std::string& bytes) const {
    check_range(begin, n);
    bytes.resize(n * record_size);
    const std::size_t got = read_at(data_offset + begin * record_size, bytes.size(), bytes.data());
    if (got < bytes.size()) {
      const std::uint64_t at = begin + got / record_size;
      fail(path,
           las ? fmt::format("truncated point data at point {} (the header declares {})", at, count)
               : fmt::format("truncated binary body at vertex {} (the header declares {})", at,
                             count));
    }
  }
};

std::shared_ptr<const StreamSource> source_of(const PointStream& stream) {
  return stream.source_;
}

namespace {

[[noreturn]] void not_streamable(const std::filesystem::path& path, const std::string& why) {
  fail(path, "cannot read in ranges: " + why);
}

void open_file(StreamSource& source) {
  const std::filesystem::path& path = source.path;
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (status.type() == std::filesystem::file_type::not_found) {
    fail(path, "no such file", error ? error.value() : ENOENT);  // ENOTDIR: "file.txt/a.ply"
  }
  if (std::filesystem::is_directory(status)) fail(path, "cannot open: is a directory", EISDIR);
  source.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (source.fd < 0) fail_errno(path, "cannot open", errno);
  struct stat info {};
  if (::fstat(source.fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    not_streamable(path, "not a regular file");
  }
  source.file_size = static_cast<std::uint64_t>(info.st_size);
  if (source.file_size == 0) fail(path, "empty file, contains no points");
}

/// The file's first bytes up to and including the end_header line (or all of them, up to
/// 64 MiB, when there is none: the parser then says what is wrong).
std::string read_ply_header_bytes(const StreamSource& source) {
  constexpr std::size_t kChunk = 1 << 16;
  constexpr std::size_t kLimit = std::size_t{1} << 26;
  std::string bytes;
  std::size_t line_start = 0;
  std::vector<std::string_view> tokens;
  while (bytes.size() < kLimit) {
    const std::size_t old_size = bytes.size();
    bytes.resize(old_size + kChunk);
    bytes.resize(old_size + source.read_at(old_size, kChunk, bytes.data() + old_size));
    const bool at_end = bytes.size() < old_size + kChunk;
    // No "ply" line first: refused by the parser from the first block, not read on for 64 MiB.
    if (old_size == 0 && !at_end && !may_begin_ply(bytes)) return bytes;
    for (std::size_t end; (end = bytes.find('\n', line_start)) != std::string::npos;) {
      split_blanks(std::string_view(bytes).substr(line_start, end - line_start), tokens);
      line_start = end + 1;
      if (!tokens.empty() && tokens[0] == "end_header") {
        bytes.resize(line_start);
        return bytes;
      }
    }
    if (at_end) break;
  }
  return bytes;
}

void open_ply(StreamSource& source) {
  const std::filesystem::path& path = source.path;
  const std::string bytes = read_ply_header_bytes(source);
  const PlyHeader header = parse_ply_header(path, bytes);
  if (header.format == PlyFormat::Ascii) {
    not_streamable(path, "an ascii PLY (only binary PLY records have a fixed size)");
  }
  check_ply_counts_fit(path, header, source.file_size - header.body_offset);
  const int vertex_index = find_ply_element(header, "vertex");
  if (vertex_index < 0) fail(path, "no vertex element");
  const PlyElement& vertex = header.elements[vertex_index];
  require_ply_coordinates(path, vertex);
  for (const PlyProperty& property : vertex.properties) {
    if (property.is_list) {
      not_streamable(path, fmt::format("the vertex element has the list property {} (records of "
                                       "varying size)",
                                       property.name));
    }
  }
  std::uint64_t offset = header.body_offset;
  for (int e = 0; e < vertex_index; ++e) {
    const PlyElement& element = header.elements[e];
    // Nothing is stored, whatever the count says; or no instance (PCL's "element face 0").
    if (element.properties.empty() || element.count == 0) continue;
    if (element.has_lists()) {
      not_streamable(path, fmt::format("the element {} before the vertices has a list property "
                                       "(instances of varying size)",
                                       element.name));
    }
    offset += element.count * element.min_binary_size();
  }
  if (vertex.count == 0) fail(path, "contains no points");

  std::vector<std::size_t> at(vertex.properties.size());
  std::size_t record = 0;
  for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
    at[p] = record;
    record += ply_type_size(vertex.properties[p].type);
  }
  auto value_at = [&](int p) { return PlyValueAt{at[p], vertex.properties[p].type}; };
  const PlyVertexFields fields = ply_vertex_fields(vertex);
  for (int axis = 0; axis < 3; ++axis) source.position[axis] = value_at(fields.position[axis]);
  source.normals = fields.normal[0] >= 0;
  if (source.normals) {
    for (int axis = 0; axis < 3; ++axis) {
      source.normal[axis] = value_at(fields.normal[axis]);
      source.double_normals |= source.normal[axis].type == PlyType::Float64;
    }
  }
  source.comments = header.comments;
  for (const int p : fields.scalars) {
    // PlyType and ScalarType list the eight types in the same order.
    source.scalars.push_back(
        {vertex.properties[p].name, static_cast<ScalarType>(vertex.properties[p].type)});
    source.scalar_values.push_back(value_at(p));
  }
  source.swap =
      (header.format == PlyFormat::BinaryBigEndian) != (std::endian::native == std::endian::big);
  source.count = vertex.count;
  source.data_offset = offset;
  source.record_size = record;
}

void open_las(StreamSource& source) {
  const std::filesystem::path& path = source.path;
  // The header block and the VLRs: at least 375 bytes, or up to the point data (parse_header).
  std::string& prefix = source.prefix;
  prefix.resize(std::min<std::uint64_t>(source.file_size, las::kHeaderSize14));
  prefix.resize(source.read_at(0, prefix.size(), prefix.data()));
  if (prefix.size() >= las::kPointDataOffsetAt + 4) {
    const std::uint64_t data_offset = las::load_le<std::uint32_t>(prefix, las::kPointDataOffsetAt);
    if (data_offset > prefix.size() && data_offset <= source.file_size) {
      const std::size_t old_size = prefix.size();
      prefix.resize(data_offset);
      prefix.resize(old_size +
                    source.read_at(old_size, data_offset - old_size, prefix.data() + old_size));
    }
  }
  source.header = las::parse_header(path, prefix, source.file_size);
  las::check_point_count(path, source.header, source.file_size);
  source.specs = las::record_fields(prefix, source.header);
  source.normal_specs = las::take_normal_fields(source.specs);
  source.normals = !source.normal_specs.empty();
  for (const las::FieldSpec& spec : source.normal_specs) {
    source.double_normals |= las::scalar_type_of(spec) == ScalarType::float64;
  }
  for (const las::FieldSpec& spec : source.specs) {
    source.scalars.push_back({spec.name, las::scalar_type_of(spec)});
  }
  prefix.resize(source.header.point_data_offset);
  source.las = true;
  source.count = source.header.point_count;
  source.data_offset = source.header.point_data_offset;
  source.record_size = source.header.record_length;
}

}  // namespace

std::string read_ply_header(const std::filesystem::path& path) {
  StreamSource source;
  source.path = path;
  open_file(source);
  return read_ply_header_bytes(source);
}

// ---------------------------------------------------------------- output

/// Where an output scalar's values come from.
struct OutputField {
  enum class From { input, sigma, lattice };
  FieldInfo info;  // name, type, description written
  From from = From::input;
  std::size_t input = 0;  // the input scalar, for From::input
};

/// What encode_records needs: the input, the output's fields and the writer's record layout.
struct StreamEncoder {
  std::shared_ptr<const StreamSource> source;  // the input
  std::filesystem::path output;                // for messages
  bool las = false;                            // LAS output, else PLY
  bool lattice = false;                        // lattice values are given
  std::vector<OutputField> fields;             // the output cloud's scalars, in order
  PlyRecordLayout ply;                         // PLY output: the record
  las::LasPlan plan;                           // LAS output: the plan
};

namespace {

/// The scalars of `vbnoise estimate`'s output (see estimate_output) for input scalars `input`.
std::vector<OutputField> estimate_output_fields(const std::vector<FieldInfo>& input, bool las,
                                                bool lattice, bool quality,
                                                bool double_sigma = false) {
  using From = OutputField::From;
  std::vector<OutputField> fields;
  for (std::size_t k = 0; k < input.size(); ++k) {
    const std::string& name = input[k].name;
    // A PLY output replaces an earlier estimate's fields (an output read again); an input's
    // own quality (MeshLab writes one) only when --quality writes a new one.
    const bool replaced =
        name == "scalar_sigma" || name == "scalar_lattice" || (quality && name == "quality");
    if (las || !replaced) fields.push_back({input[k], From::input, k});
  }
  if (las) {
    fields.push_back({{"sigma", ScalarType::float64, "noise sigma (CRS units)"}, From::sigma});
    if (lattice) {
      fields.push_back({{"lattice", ScalarType::float32, "VB lattice side m (1)"}, From::lattice});
    }
    return fields;
  }
  const ScalarType sigma = double_sigma ? ScalarType::float64 : ScalarType::float32;
  fields.push_back({{"scalar_sigma", sigma}, From::sigma});
  if (lattice) fields.push_back({{"scalar_lattice", ScalarType::float32}, From::lattice});
  if (quality) fields.push_back({{"quality", sigma}, From::sigma});
  return fields;
}

std::vector<FieldInfo> infos(const std::vector<OutputField>& fields) {
  std::vector<FieldInfo> result;
  for (const OutputField& field : fields) result.push_back(field.info);
  return result;
}

bool is_las_path(const std::filesystem::path& path) {
  return to_lower(path.extension().string()) == ".las";
}

void check_values(const char* what, std::size_t given, std::size_t expected) {
  if (given != expected) {
    throw std::invalid_argument(
        fmt::format("encode_records: {} {} values for {} records", given, what, expected));
  }
}

}  // namespace
}  // namespace detail

// ---------------------------------------------------------------- PointStream

PointStream::PointStream(const std::filesystem::path& path) {
  auto source = std::make_shared<detail::StreamSource>();
  source->path = path;
  const std::string extension = detail::to_lower(path.extension().string());
  detail::check_known_extension(path);  // an unknown one says so, as read_point_cloud does
  if (extension != ".ply" && extension != ".las") {
    detail::not_streamable(
        path, fmt::format("only binary PLY and uncompressed LAS can be ({} is read whole)",
                          detail::quote_token(path.extension().string())));
  }
  detail::open_file(*source);
  if (extension == ".ply") {
    detail::open_ply(*source);
  } else {
    detail::open_las(*source);
  }
  source_ = std::move(source);
}

bool PointStream::streamable(const std::filesystem::path& path) {
  try {
    PointStream stream(path);
    return true;
  } catch (const IoError&) {
    return false;
  }
}

const std::filesystem::path& PointStream::path() const {
  return source_->path;
}
std::uint64_t PointStream::size() const {
  return source_->count;
}
bool PointStream::has_normals() const {
  return source_->normals;
}
std::size_t PointStream::record_size() const {
  return source_->record_size;
}

std::uint64_t PointStream::record_offset(std::uint64_t i) const {
  return source_->data_offset + i * source_->record_size;
}

std::vector<ScalarField> PointStream::scalar_fields() const {
  std::vector<ScalarField> fields;
  for (const detail::FieldInfo& info : source_->scalars) {
    fields.push_back({info.name, {}, info.type, info.description});
  }
  return fields;
}

int PointStream::field_index(std::string_view name) const {
  for (std::size_t f = 0; f < source_->scalars.size(); ++f) {
    if (source_->scalars[f].name == name) return static_cast<int>(f);
  }
  return -1;
}

void PointStream::read_records(std::uint64_t begin, std::size_t count, std::string& bytes) const {
  source_->read_records(begin, count, bytes);
}

void PointStream::read(std::uint64_t begin, std::size_t count,
                       std::vector<Eigen::Vector3d>& positions,
                       std::vector<Eigen::Vector3d>& normals) const {
  const detail::StreamSource& source = *source_;
  std::string bytes;
  source.read_records(begin, count, bytes);
  positions.resize(count);
  normals.resize(source.normals ? count : 0);
  for (std::size_t i = 0; i < count; ++i) {
    const char* record = bytes.data() + i * source.record_size;
    positions[i] = source.position_of(record, begin + i);
    if (source.normals) normals[i] = source.normal_of(record);
  }
}

void PointStream::read_scalar(std::size_t field, std::uint64_t begin, std::size_t count,
                              std::vector<double>& values) const {
  const detail::StreamSource& source = *source_;
  if (field >= source.scalars.size()) {
    throw std::out_of_range(fmt::format("{}: no scalar field {} ({} fields)", source.path.string(),
                                        field, source.scalars.size()));
  }
  std::string bytes;
  source.read_records(begin, count, bytes);
  values.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    values[i] = source.scalar_of(bytes.data() + i * source.record_size, field);
  }
}

// ---------------------------------------------------------------- output

bool sigma_needs_double(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const double span = (hi - lo).cwiseAbs().maxCoeff();
  return span > 1e30 || (span > 0.0 && span < 1e-20);
}

PointCloud estimate_output(const PointCloud& input, std::span<const double> sigma,
                           std::span<const double> lattice, const std::filesystem::path& output,
                           bool quality) {
  using From = detail::OutputField::From;
  const bool las = detail::is_las_path(output);
  std::vector<detail::FieldInfo> input_fields;
  for (const ScalarField& field : input.scalars) {
    input_fields.push_back({field.name, field.type, field.description});
  }
  PointCloud out;
  out.positions = input.positions;
  out.normals = input.normals;
  out.double_normals = input.double_normals;
  if (las) out.las = input.las;
  if (!las) out.comments = input.comments;
  const Box box = bounding_box(input.positions);
  const bool double_sigma = !input.positions.empty() && sigma_needs_double(box.lo, box.hi);
  for (const detail::OutputField& field :
       detail::estimate_output_fields(input_fields, las, !lattice.empty(), quality, double_sigma)) {
    ScalarField scalar{field.info.name, {}, field.info.type, field.info.description};
    if (field.from == From::input) {
      scalar.values = input.scalars[field.input].values;
    } else {
      const std::span<const double> values = field.from == From::sigma ? sigma : lattice;
      scalar.values.assign(values.begin(), values.end());
    }
    out.scalars.push_back(std::move(scalar));
  }
  return out;
}

void check_estimate_output(const PointCloud& input, const std::filesystem::path& output,
                           const StreamOutputOptions& options) {
  using From = detail::OutputField::From;
  std::vector<detail::FieldInfo> input_fields, added;
  for (const ScalarField& field : input.scalars) {
    input_fields.push_back({field.name, field.type, field.description});
  }
  if (!detail::is_las_path(output)) {
    // The names write_ply refuses (an input scalar nx beside the normals), before the estimate.
    const std::vector<detail::FieldInfo> written = detail::infos(
        detail::estimate_output_fields(input_fields, false, options.lattice, options.quality));
    detail::check_ply_scalar_names(output, written, input.has_normals());
    return;
  }
  // A LAS output is the input's fields, then the added ones (estimate_output).
  for (const detail::OutputField& field :
       detail::estimate_output_fields(input_fields, true, options.lattice, options.quality)) {
    if (field.from != From::input) added.push_back(field.info);
  }
  detail::check_las_file(output, input, added);
}

namespace {

/// A tally of records [begin, end): the bounds of their positions, with las::PositionBounds'
/// fold, and their counts per return number, with las::count_returns'. Tallies of consecutive
/// ranges fold in range order to the whole input's, bit for bit.
struct Tally {
  detail::las::PositionBounds bounds;
  std::array<std::uint64_t, 15> by_return{};
};

/// A tally's bytes, little-endian whatever the machine (ranks may differ): per axis the bounds'
/// lo, hi, min, max (doubles), the 15 counts (uint64), then 1 byte, 1 when no record was seen.
constexpr std::size_t kTallyBytes = (3 * 4 + 15) * sizeof(std::uint64_t) + 1;

std::string tally_bytes(const Tally& tally) {
  std::string bytes(kTallyBytes, '\0');
  std::size_t at = 0;
  const auto put = [&](auto value) {
    detail::las::store_le(bytes, at, value);
    at += sizeof value;
  };
  const detail::las::PositionBounds& b = tally.bounds;
  for (int axis = 0; axis < 3; ++axis) {
    put(b.lo[axis]);
    put(b.hi[axis]);
    put(b.min[axis]);
    put(b.max[axis]);
  }
  for (const std::uint64_t n : tally.by_return) put(n);
  bytes[at] = b.empty ? 1 : 0;
  return bytes;
}

/// The tallies of every range, in range order, folded; an empty tally (a PLY output's) counts
/// as no records. std::invalid_argument for bytes that are no tally.
Tally folded(std::span<const std::string> tallies) {
  Tally total;
  for (const std::string& bytes : tallies) {
    if (bytes.empty()) continue;
    if (bytes.size() != kTallyBytes) {
      throw std::invalid_argument(fmt::format("stream_output_layout: a tally of {} bytes (not {})",
                                              bytes.size(), kTallyBytes));
    }
    std::size_t at = 0;
    const auto get = [&](auto& value) {
      value = detail::las::load_le<std::remove_reference_t<decltype(value)>>(bytes, at);
      at += sizeof value;
    };
    Tally next;
    detail::las::PositionBounds& b = next.bounds;
    for (int axis = 0; axis < 3; ++axis) {
      get(b.lo[axis]);
      get(b.hi[axis]);
      get(b.min[axis]);
      get(b.max[axis]);
    }
    for (std::uint64_t& n : next.by_return) get(n);
    b.empty = bytes[at] != 0;
    total.bounds.add(next.bounds);
    for (std::size_t r = 0; r < 15; ++r) total.by_return[r] += next.by_return[r];
  }
  return total;
}

std::shared_ptr<detail::StreamEncoder> output_encoder(const PointStream& input,
                                                      const std::filesystem::path& output,
                                                      const StreamOutputOptions& options) {
  const std::string extension = detail::to_lower(output.extension().string());
  if (extension != ".ply" && extension != ".las") {
    detail::fail(output, fmt::format("cannot write {} (supported: .ply .las)",
                                     detail::quote_token(output.extension().string())));
  }
  auto encoder = std::make_shared<detail::StreamEncoder>();
  encoder->source = detail::source_of(input);
  encoder->output = output;
  encoder->las = extension == ".las";
  encoder->lattice = options.lattice;
  encoder->fields =
      detail::estimate_output_fields(encoder->source->scalars, encoder->las, options.lattice,
                                     options.quality, options.double_sigma);
  return encoder;
}

/// A LAS output's plan, from the bounds of all records (they set a new file's scale and offset).
void plan_las_output(detail::StreamEncoder& encoder, const detail::las::PositionBounds& bounds) {
  const detail::StreamSource& source = *encoder.source;
  std::shared_ptr<LasSource> las_source;
  if (source.las) {
    const std::uint64_t records_end = source.data_offset + source.count * source.record_size;
    // The trailer (EVLRs, waveforms: often larger than the points) is copied from the file by
    // copy_trailer, never held whole.
    las_source = detail::las::make_source(source.prefix, source.header, {}, {},
                                          source.file_size - records_end);
  }
  encoder.plan =
      detail::las::make_las_plan(encoder.output, las_source.get(), source.count, source.normals,
                                 source.double_normals, detail::infos(encoder.fields), bounds);
}

void check_range(const PointStream& input, std::uint64_t begin, std::uint64_t end,
                 std::size_t chunk) {
  if (chunk == 0) throw std::invalid_argument("stream_output_layout: chunk must be positive");
  if (begin > end || end > input.size()) {
    throw std::invalid_argument(
        fmt::format("stream_output_layout: records [{}, {}) of {}", begin, end, input.size()));
  }
}

}  // namespace

std::string output_bounds_tally(const PointStream& input, const std::filesystem::path& output,
                                const StreamOutputOptions& options, std::uint64_t begin,
                                std::uint64_t end, std::size_t chunk) {
  check_range(input, begin, end, chunk);
  const auto encoder = output_encoder(input, output, options);
  if (!encoder->las) return {};
  // write_las puts the bounds of the positions and the counts per return number of the records
  // written in the header, so they are computed here by a streamed pass in point order, with
  // the writer's own folds: the input header's bounds and counts need not be the writer's.
  const detail::StreamSource& source = *encoder->source;
  Tally tally;
  std::string records;
  for (std::uint64_t at = begin; at < end; at += chunk) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(chunk, end - at));
    source.read_records(at, n, records);
    for (std::size_t i = 0; i < n; ++i) {
      tally.bounds.add(source.position_of(records.data() + i * source.record_size, at + i));
    }
    // The records written start with the input's: their return numbers are the input's.
    if (source.las) {
      detail::las::count_returns(source.header.point_format, records, source.record_size,
                                 tally.by_return);
    }
  }
  return tally_bytes(tally);
}

std::string output_returns_tally(const PointStream& input, const std::filesystem::path& output,
                                 const StreamOutputOptions& options,
                                 std::span<const std::string> bounds, std::uint64_t begin,
                                 std::uint64_t end, std::size_t chunk) {
  check_range(input, begin, end, chunk);
  const auto encoder = output_encoder(input, output, options);
  if (!encoder->las || encoder->source->las) return {};  // none, or counted with the bounds
  // Records made anew: count on them, as written.
  plan_las_output(*encoder, folded(bounds).bounds);
  StreamOutputLayout layout;
  layout.record_size = encoder->plan.record_length;
  layout.encoder = encoder;
  Tally tally;
  std::string records, encoded;
  std::vector<double> zeros(std::min<std::uint64_t>(chunk, end - begin), 0.0);
  for (std::uint64_t at = begin; at < end; at += chunk) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(chunk, end - at));
    input.read_records(at, n, records);
    const std::span<const double> values(zeros.data(), n);
    encode_records(layout, at, records, values,
                   options.lattice ? values : std::span<const double>(), encoded);
    detail::las::count_returns(encoder->plan.point_format, encoded, layout.record_size,
                               tally.by_return);
  }
  return tally_bytes(tally);
}

StreamOutputLayout stream_output_layout(const PointStream& input,
                                        const std::filesystem::path& output,
                                        const StreamOutputOptions& options,
                                        std::span<const std::string> bounds,
                                        std::span<const std::string> returns) {
  const auto encoder = output_encoder(input, output, options);
  const detail::StreamSource& source = *encoder->source;
  StreamOutputLayout layout;
  layout.count = source.count;
  if (!encoder->las) {
    detail::PlyRecordLayout& ply = encoder->ply;
    ply.normals = source.normals;
    ply.double_normals = source.double_normals;
    ply.scalars = detail::infos(encoder->fields);
    ply.comments = source.comments;
    detail::check_ply_scalar_names(output, ply.scalars, ply.normals);
    layout.header = detail::ply_header(ply, source.count);
    layout.record_size = detail::ply_record_size(ply);
    layout.encoder = encoder;
    return layout;
  }
  const Tally all = folded(bounds);
  plan_las_output(*encoder, all.bounds);
  const std::array<std::uint64_t, 15> by_return =
      source.las ? all.by_return : folded(returns).by_return;
  layout.record_size = encoder->plan.record_length;
  layout.trailer_size = encoder->plan.trailer_size;
  layout.trailer_at = source.data_offset + source.count * source.record_size;
  layout.header = detail::las::las_head(encoder->plan, source.count, all.bounds, by_return);
  layout.encoder = encoder;
  return layout;
}

StreamOutputLayout stream_output_layout(const PointStream& input,
                                        const std::filesystem::path& output,
                                        const StreamOutputOptions& options, std::size_t chunk) {
  const std::string bounds = output_bounds_tally(input, output, options, 0, input.size(), chunk);
  const std::string returns =
      output_returns_tally(input, output, options, {&bounds, 1}, 0, input.size(), chunk);
  return stream_output_layout(input, output, options, {&bounds, 1}, {&returns, 1});
}

void encode_records(const StreamOutputLayout& layout, std::uint64_t begin,
                    std::string_view input_records, std::span<const double> sigma,
                    std::span<const double> lattice, std::string& out) {
  using From = detail::OutputField::From;
  if (!layout.encoder) throw std::invalid_argument("encode_records: a layout without an encoder");
  const detail::StreamEncoder& encoder = *layout.encoder;
  const detail::StreamSource& source = *encoder.source;
  if (input_records.size() % source.record_size != 0) {
    throw std::invalid_argument(fmt::format("encode_records: {} bytes are not whole records of {}",
                                            input_records.size(), source.record_size));
  }
  const std::size_t n = input_records.size() / source.record_size;
  detail::check_values("sigma", sigma.size(), n);
  detail::check_values("lattice", lattice.size(), encoder.lattice ? n : 0);
  out.resize(n * layout.record_size);
  const std::vector<detail::OutputField>& fields = encoder.fields;
  const std::size_t value_count = encoder.las ? encoder.plan.inputs.size() : fields.size();
  std::vector<double> values(value_count);
  const Eigen::Vector3d no_normal = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const char* record = input_records.data() + i * source.record_size;
    const Eigen::Vector3d position = source.position_of(record, begin + i);
    const Eigen::Vector3d normal = source.normals ? source.normal_of(record) : no_normal;
    auto value = [&](std::size_t f) {
      const detail::OutputField& field = fields[f];
      if (field.from == From::sigma) return sigma[i];
      if (field.from == From::lattice) return lattice[i];
      return source.scalar_of(record, field.input);
    };
    char* at = out.data() + i * layout.record_size;
    if (!encoder.las) {
      for (std::size_t f = 0; f < fields.size(); ++f) values[f] = value(f);
      detail::encode_ply_record(at, encoder.ply, position, normal, values.data());
      continue;
    }
    for (std::size_t v = 0; v < value_count; ++v) {
      const std::size_t input = encoder.plan.inputs[v];  // a field, or a normal coordinate
      values[v] = input < fields.size() ? value(input) : normal[input - fields.size()];
    }
    detail::las::check_las_values(encoder.output, encoder.plan, values.data(), begin + i);
    detail::las::encode_las_record(encoder.plan, std::string_view(record, source.record_size),
                                   position, values.data(), at);
  }
}

namespace {

/// Reads the input `chunk` records at a time and encodes their output records, with the values
/// that `values` gives, handing each chunk's bytes to `take`: what write_stream_output writes
/// and check_stream_output only checks.
void encode_in_chunks(const StreamOutputLayout& layout, const PointStream& input,
                      const StreamValues& values, std::size_t chunk,
                      const std::function<void(const std::string&)>& take) {
  std::string records, encoded;
  std::vector<double> sigma, lattice;
  for (std::uint64_t begin = 0; begin < layout.count; begin += chunk) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(chunk, layout.count - begin));
    input.read_records(begin, n, records);
    sigma.clear();
    lattice.clear();
    values(begin, n, sigma, lattice);
    encode_records(layout, begin, records, sigma, lattice, encoded);
    take(encoded);
  }
}

}  // namespace

void check_stream_output(const std::filesystem::path& output, const PointStream& input,
                         const StreamOutputOptions& options, std::size_t chunk) {
  const auto encoder = output_encoder(input, output, options);
  if (!encoder->las) {
    stream_output_layout(input, output, options, chunk);  // PLY: names, from the header only
    return;
  }
  if (encoder->source->las) {
    // A LAS input's records are kept as they are: the plan (names, sizes, a field the new sigma
    // cannot replace) is all there is to check, and the bounds do not change it.
    plan_las_output(*encoder, detail::las::PositionBounds{});
    return;
  }
  // NaN values: a double field, never refused; the input's own values are the ones checked.
  const StreamValues no_values = [&options](std::uint64_t, std::size_t n,
                                            std::vector<double>& sigma,
                                            std::vector<double>& lattice) {
    sigma.assign(n, std::numeric_limits<double>::quiet_NaN());
    lattice.assign(options.lattice ? n : 0, std::numeric_limits<double>::quiet_NaN());
  };
  encode_in_chunks(stream_output_layout(input, output, options, chunk), input, no_values, chunk,
                   [](const std::string&) {});
}

void copy_trailer(const StreamOutputLayout& layout,
                  const std::function<void(std::string_view)>& part, std::size_t chunk) {
  if (layout.trailer_size == 0) return;
  const detail::StreamSource& source = *layout.encoder->source;
  std::string buffer(static_cast<std::size_t>(std::min<std::uint64_t>(chunk, layout.trailer_size)),
                     '\0');
  for (std::uint64_t done = 0; done < layout.trailer_size;) {
    const auto n = static_cast<std::size_t>(
        std::min<std::uint64_t>(buffer.size(), layout.trailer_size - done));
    if (source.read_at(layout.trailer_at + done, n, buffer.data()) < n) {
      detail::fail(source.path, "the file was shortened while it was read (its EVLRs are cut)");
    }
    part(std::string_view(buffer.data(), n));
    done += n;
  }
}

void write_stream_output(const std::filesystem::path& output, const PointStream& input,
                         const StreamOutputOptions& options, const StreamValues& values,
                         std::size_t chunk) {
  const StreamOutputLayout layout = stream_output_layout(input, output, options, chunk);
  detail::AtomicFileWriter file(output);
  file.write(layout.header);
  encode_in_chunks(layout, input, values, chunk,
                   [&file](const std::string& encoded) { file.write(encoded); });
  copy_trailer(layout, [&file](std::string_view part) { file.write(part); });
  file.commit();
}

}  // namespace vbnoise::io
