// PointStream and the streamed output: small PLY and LAS files made here (by hand, byte by byte,
// and by the project's writers) read in ranges must give read_point_cloud's values bit for bit,
// and write_stream_output (or header + records encoded in any order + trailer) must give the
// in-memory writers' files byte for byte; truncated and unstreamable files are refused clearly.
#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "io_test_util.hpp"
#include "vbnoise/io/point_stream.hpp"

namespace vbnoise::test {
namespace {

using io::PointStream;

std::uint64_t bits(double value) {
  return std::bit_cast<std::uint64_t>(value);
}

void expect_same_bits(const Eigen::Vector3d& a, const Eigen::Vector3d& b, std::size_t i) {
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_EQ(bits(a[axis]), bits(b[axis])) << "point " << i << " axis " << axis;
  }
}

// ---------------------------------------------------------------- PLY made by hand

struct PlyProperty {
  std::string type;  // PLY type name
  std::string name;
};

struct PlySpec {
  std::string label;
  bool big_endian = false;
  bool double_coordinates = true;
  bool normals = false;
  bool extras = false;          // scalars of every type between and after the coordinates
  bool element_before = false;  // a fixed-size element before the vertices
  bool face_after = false;      // a face element (lists) after the vertices
  std::size_t points = 29;
  int nan_at = -1;  // a NaN y coordinate at this vertex
};

std::vector<PlyProperty> ply_properties(const PlySpec& spec) {
  const std::string coordinate = spec.double_coordinates ? "double" : "float";
  std::vector<PlyProperty> properties = {{coordinate, "x"}};
  if (spec.extras) properties.push_back({"uchar", "red"});
  properties.push_back({coordinate, "y"});
  properties.push_back({coordinate, "z"});
  if (spec.normals) {
    properties.insert(properties.end(), {{"float", "nx"}, {"float", "ny"}, {"float", "nz"}});
  }
  if (spec.extras) {
    properties.insert(properties.end(), {{"short", "label"},
                                         {"uint", "id"},
                                         {"char", "tag"},
                                         {"ushort", "intensity"},
                                         {"uchar", "green"},
                                         {"uint8", "blue"},
                                         {"float", "scalar_sigma"},
                                         {"int", "classification"},
                                         {"float64", "weight"},
                                         {"float", "quality"}});
  }
  return properties;
}

/// A value of PLY type `type`, appended in the file's byte order.
void append_ply_value(std::string& out, const std::string& type, double value, bool big) {
  if (type == "char") return append_bytes(out, static_cast<std::int8_t>(value), big);
  if (type == "uchar" || type == "uint8") {
    return append_bytes(out, static_cast<std::uint8_t>(value), big);
  }
  if (type == "short") return append_bytes(out, static_cast<std::int16_t>(value), big);
  if (type == "ushort") return append_bytes(out, static_cast<std::uint16_t>(value), big);
  if (type == "int") return append_bytes(out, static_cast<std::int32_t>(value), big);
  if (type == "uint") return append_bytes(out, static_cast<std::uint32_t>(value), big);
  if (type == "float") return append_bytes(out, static_cast<float>(value), big);
  append_bytes(out, value, big);
}

std::string ply_bytes(const PlySpec& spec) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const std::vector<PlyProperty> properties = ply_properties(spec);
  std::string out = "ply\nformat ";
  out += spec.big_endian ? "binary_big_endian 1.0\n" : "binary_little_endian 1.0\n";
  // Written back after the writer's own, streamed or not.
  out += "comment made by test_point_stream\nobj_info a scanner, serial 42\n";
  if (spec.element_before) out += "element camera 2\nproperty float view\nproperty uchar id\n";
  out += "element vertex " + std::to_string(spec.points) + "\n";
  for (const PlyProperty& p : properties) out += "property " + p.type + " " + p.name + "\n";
  if (spec.extras) out += "comment after the vertex properties\n";
  if (spec.face_after) out += "element face 2\nproperty list uchar int vertex_indices\n";
  out += "end_header\n";
  if (spec.element_before) {
    for (int i = 0; i < 2; ++i) {
      append_ply_value(out, "float", 0.5 * i, spec.big_endian);
      append_ply_value(out, "uchar", i, spec.big_endian);
    }
  }
  for (std::size_t i = 0; i < spec.points; ++i) {
    for (const PlyProperty& p : properties) {
      double value = 0.0;
      if (p.name == "x" || p.name == "y" || p.name == "z") {
        value = 1000.0 * uniform(random) + 1e-7 * i;
        if (i == 3 && p.name == "x") value = -0.0;
        if (static_cast<int>(i) == spec.nan_at && p.name == "y") {
          value = std::numeric_limits<double>::quiet_NaN();
        }
      } else if (p.type == "float" || p.type == "float64") {
        value = uniform(random) * (p.name == "weight" ? 1e10 : 1.0);
      } else if (p.type == "char") {
        value = std::floor(127 * uniform(random));
      } else if (p.type == "short") {
        value = std::floor(30000 * uniform(random));
      } else if (p.type == "int") {
        value = static_cast<double>(i % 7);
      } else {  // unsigned
        value = std::floor(255 * std::abs(uniform(random))) + (p.type == "uint" ? 4e9 : 0.0);
      }
      append_ply_value(out, p.type, value, spec.big_endian);
    }
  }
  if (spec.face_after) {
    for (int f = 0; f < 2; ++f) {
      append_ply_value(out, "uchar", 3, spec.big_endian);
      for (int c = 0; c < 3; ++c) append_ply_value(out, "int", f + c, spec.big_endian);
    }
  }
  return out;
}

// ---------------------------------------------------------------- LAS made by hand

struct LasSpec {
  std::string label;
  int minor = 2;
  int format = 0;
  bool extra_bytes = false;  // 7 bytes: described uint16 height, scaled float amplitude, 1 raw
  bool vlr = false;          // one VLR before the points (and the Extra Bytes one)
  bool evlr = false;         // one EVLR after the points (LAS 1.4)
  std::size_t points = 31;
};

constexpr std::size_t kMinRecord[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

std::string padded(const std::string& text, std::size_t size) {
  std::string out = text;
  out.resize(size, '\0');
  return out;
}

std::string vlr_bytes(const std::string& user, std::uint16_t record_id,
                      const std::string& payload) {
  std::string out;
  append_bytes(out, std::uint16_t{0});
  out += padded(user, 16);
  append_bytes(out, record_id);
  append_bytes(out, static_cast<std::uint16_t>(payload.size()));
  out += padded("a test record", 32);
  return out + payload;
}

std::string descriptor(std::uint8_t type, std::uint8_t options, const std::string& name,
                       double scale) {
  std::string out(192, '\0');
  out[2] = static_cast<char>(type);
  out[3] = static_cast<char>(options);
  out.replace(4, name.size(), name);
  std::memcpy(out.data() + 112, &scale, sizeof scale);
  return out;
}

std::string las_bytes(const LasSpec& spec) {
  const std::size_t header_size = spec.minor <= 2 ? 227 : spec.minor == 3 ? 235 : 375;
  std::string vlrs;
  std::uint32_t vlr_count = 0;
  if (spec.vlr) {
    vlrs += vlr_bytes("vbnoise-test", 7, "a projection, say");
    ++vlr_count;
  }
  std::size_t extra = 0;
  if (spec.extra_bytes) {
    vlrs += vlr_bytes("LASF_Spec", 4,
                      descriptor(3, 0, "height", 1.0) + descriptor(9, 0x08, "amplitude", 0.5));
    ++vlr_count;
    extra = 2 + 4 + 1;  // the last byte is not described
  }
  const std::size_t record_length = kMinRecord[spec.format] + extra;
  const std::size_t data_offset = header_size + vlrs.size();
  const std::uint64_t records_end = data_offset + spec.points * record_length;
  std::string out = "LASF";
  append_bytes(out, std::uint16_t{0x1234});  // file source id
  append_bytes(out, std::uint16_t{0x0001});  // global encoding
  out += std::string(16, 'G');               // GUID
  out += static_cast<char>(1);
  out += static_cast<char>(spec.minor);
  out += padded("test system", 32) + padded("test_point_stream", 32);
  append_bytes(out, std::uint16_t{77});
  append_bytes(out, std::uint16_t{2023});
  append_bytes(out, static_cast<std::uint16_t>(header_size));
  append_bytes(out, static_cast<std::uint32_t>(data_offset));
  append_bytes(out, vlr_count);
  out += static_cast<char>(spec.format);
  append_bytes(out, static_cast<std::uint16_t>(record_length));
  const bool legacy = spec.minor < 4 || spec.format <= 5;
  append_bytes(out, static_cast<std::uint32_t>(legacy ? spec.points : 0));
  out.append(5 * 4, '\0');  // by return: left for the writer to count
  for (double scale : {0.01, 0.001, 0.25}) append_bytes(out, scale);
  for (double offset : {5.0e5, -4.2e6, 12.5}) append_bytes(out, offset);
  out.append(6 * 8, '\0');  // bounds: left for the writer to compute
  if (spec.minor >= 3) out.append(8, '\0');
  if (spec.minor >= 4) {
    append_bytes(out, spec.evlr ? records_end : std::uint64_t{0});
    append_bytes(out, std::uint32_t{spec.evlr ? 1u : 0u});
    append_bytes(out, static_cast<std::uint64_t>(spec.points));
    out.append(15 * 8, '\0');
  }
  EXPECT_EQ(out.size(), header_size);
  out += vlrs;
  std::mt19937 random(11);
  for (std::size_t i = 0; i < spec.points; ++i) {
    std::string record(record_length, '\0');
    for (char& c : record) c = static_cast<char>(random());
    for (int axis = 0; axis < 3; ++axis) {
      const auto raw = static_cast<std::int32_t>(random() % 2000001) - 1000000;
      std::memcpy(record.data() + 4 * axis, &raw, 4);
    }
    const int returns = spec.format >= 6 ? 15 : 5;
    const int number = static_cast<int>(i % (returns + 2));  // 0 and too-high numbers too
    record[14] = static_cast<char>(spec.format >= 6 ? (number & 0x0F) | ((i % 3) << 4)
                                                    : (number & 0x07) | ((i % 3) << 3));
    out += record;
  }
  if (spec.evlr) {
    std::string evlr;
    append_bytes(evlr, std::uint16_t{0});
    evlr += padded("vbnoise-test", 16);
    append_bytes(evlr, std::uint16_t{9});
    append_bytes(evlr, std::uint64_t{13});
    evlr += padded("an extended record", 32);
    out += evlr + "thirteen byte";
  }
  return out;
}

// ---------------------------------------------------------------- inputs

struct Input {
  std::string name;   // file name
  std::string bytes;  // contents
};

std::vector<Input> inputs() {
  std::vector<Input> all;
  const std::vector<PlySpec> ply = {
      {"ply_le_double", false, true, false, false, false, false},
      {"ply_be_float_normals", true, false, true, false, false, false},
      {"ply_le_float_extras_face", false, false, false, true, false, true},
      {"ply_be_double_everything", true, true, true, true, true, true},
      {"ply_le_one_point", false, true, true, true, false, false, 1},
  };
  for (const PlySpec& spec : ply) all.push_back({spec.label + ".ply", ply_bytes(spec)});
  const std::vector<LasSpec> las = {
      {"las10_format0", 0, 0, false, false, false},
      {"las12_format1_vlr", 2, 1, false, true, false},
      {"las12_format3_extra", 2, 3, true, false, false},
      {"las13_format1_extra_vlr", 3, 1, true, true, false},
      {"las14_format6_extra_vlr_evlr", 4, 6, true, true, true},
      {"las14_format7_evlr", 4, 7, false, false, true},
      {"las14_format7_extra", 4, 7, true, false, false},
      {"las14_format3_vlr_evlr", 4, 3, false, true, true},
  };
  for (const LasSpec& spec : las) all.push_back({spec.label + ".las", las_bytes(spec)});
  return all;
}

/// Files written by the project's writers, as inputs: write_ply and write_las of a cloud with
/// normals, colours and other scalars (LAS format 7 with extra bytes and normals).
void add_written_inputs(const std::filesystem::path& folder,
                        std::vector<std::filesystem::path>& out) {
  PointCloud cloud;
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(-5.0, 5.0);
  ScalarField red{"red", {}, ScalarType::uint16}, green{"green", {}, ScalarType::uint16},
      blue{"blue", {}, ScalarType::uint16}, returns{"return_number", {}, ScalarType::uint8},
      height{"height", {}, ScalarType::float64, "height (m)"};
  for (int i = 0; i < 40; ++i) {
    cloud.positions.emplace_back(uniform(random), uniform(random), 0.01 * uniform(random));
    cloud.normals.push_back(Eigen::Vector3d(uniform(random), uniform(random), 1).normalized());
    red.values.push_back(i * 1000);
    green.values.push_back(65535 - i);
    blue.values.push_back(i % 2);
    returns.values.push_back(i % 4);
    height.values.push_back(uniform(random));
  }
  cloud.scalars = {red, green, blue, returns, height};
  out.push_back(folder / "written.ply");
  io::write_ply(out.back(), cloud);
  out.push_back(folder / "written.las");
  io::write_las(out.back(), cloud);
}

std::vector<std::filesystem::path> write_inputs(const TempDir& dir) {
  std::vector<std::filesystem::path> paths;
  for (const Input& input : inputs()) {
    paths.push_back(dir / input.name);
    write_text(paths.back(), input.bytes);
  }
  add_written_inputs(dir.path(), paths);
  return paths;
}

// ---------------------------------------------------------------- reading

void expect_reads_as_read_point_cloud(const std::filesystem::path& path) {
  SCOPED_TRACE(path.filename().string());
  const PointCloud cloud = io::read_point_cloud(path);
  ASSERT_TRUE(PointStream::streamable(path));
  const PointStream stream(path);
  ASSERT_EQ(stream.size(), cloud.size());
  EXPECT_EQ(stream.has_normals(), cloud.has_normals());
  const std::vector<ScalarField> fields = stream.scalar_fields();
  ASSERT_EQ(fields.size(), cloud.scalars.size());
  for (std::size_t f = 0; f < fields.size(); ++f) {
    EXPECT_EQ(fields[f].name, cloud.scalars[f].name);
    EXPECT_EQ(fields[f].type, cloud.scalars[f].type) << fields[f].name;
  }
  const std::string file = read_file(path);
  for (const std::size_t chunk : {std::size_t{1}, std::size_t{7}, cloud.size()}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    std::vector<Eigen::Vector3d> positions, normals;
    std::vector<double> values;
    std::string records;
    for (std::size_t begin = 0; begin < cloud.size(); begin += chunk) {
      const std::size_t n = std::min(chunk, cloud.size() - begin);
      stream.read(begin, n, positions, normals);
      ASSERT_EQ(positions.size(), n);
      ASSERT_EQ(normals.size(), cloud.has_normals() ? n : 0);
      for (std::size_t i = 0; i < n; ++i) {
        expect_same_bits(positions[i], cloud.positions[begin + i], begin + i);
        if (cloud.has_normals()) expect_same_bits(normals[i], cloud.normals[begin + i], begin + i);
      }
      for (std::size_t f = 0; f < fields.size(); ++f) {
        stream.read_scalar(f, begin, n, values);
        for (std::size_t i = 0; i < n; ++i) {
          EXPECT_EQ(bits(values[i]), bits(cloud.scalars[f].values[begin + i])) << fields[f].name;
        }
      }
      stream.read_records(begin, n, records);
      EXPECT_EQ(records, file.substr(stream.record_offset(begin), n * stream.record_size()));
    }
  }
}

TEST(PointStream, ReadsEveryRangeAsReadPointCloudBitForBit) {
  TempDir dir;
  for (const std::filesystem::path& path : write_inputs(dir))
    expect_reads_as_read_point_cloud(path);
}

TEST(PointStream, LasExtraBytesNxNyNzAreTheNormals) {
  // The LAS writer stores normals as the float extra bytes nx, ny, nz; both readers give them
  // back as normals (so --normals auto uses them, as for the PLY), not as three scalars.
  TempDir dir;
  const std::vector<std::filesystem::path> paths = write_inputs(dir);
  const PointCloud ply = io::read_point_cloud(dir / "written.ply");
  const PointCloud las = io::read_point_cloud(dir / "written.las");
  ASSERT_TRUE(ply.has_normals());
  ASSERT_TRUE(las.has_normals());
  EXPECT_EQ(las.normals, ply.normals);  // both floats in the files
  for (const char* name : {"nx", "ny", "nz"}) EXPECT_EQ(las.find_scalar(name), nullptr) << name;
  EXPECT_TRUE(PointStream(dir / "written.las").has_normals());
  // Written again from LAS, the records and the normals' descriptors are kept, not doubled.
  io::write_las(dir / "again.las", las);
  const PointCloud again = io::read_point_cloud(dir / "again.las");
  EXPECT_EQ(again.normals, las.normals);
  // The record length, at byte 105 of the header.
  EXPECT_EQ(read_file(dir / "again.las").substr(105, 2),
            read_file(dir / "written.las").substr(105, 2));
  // Two of the three are no normals: they stay scalars.
  PointCloud partial;
  partial.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  partial.scalars = {{"nx", {0.5, 0.5, 0.5}, ScalarType::float32},
                     {"ny", {0.25, 0.25, 0.25}, ScalarType::float32}};
  io::write_las(dir / "partial.las", partial);
  const PointCloud back = io::read_point_cloud(dir / "partial.las");
  EXPECT_FALSE(back.has_normals());
  ASSERT_NE(back.find_scalar("ny"), nullptr);
  EXPECT_EQ(back.find_scalar("ny")->values, partial.scalars[1].values);
  EXPECT_FALSE(PointStream(dir / "partial.las").has_normals());
}

TEST(PointStream, RangesPastTheEndAreRefused) {
  TempDir dir;
  const auto path = dir / "points.ply";
  write_text(path, ply_bytes({"p", false, true, false, false, false, false, 5}));
  const PointStream stream(path);
  std::vector<Eigen::Vector3d> positions, normals;
  EXPECT_THROW(stream.read(4, 2, positions, normals), std::out_of_range);
  EXPECT_THROW(stream.read(6, 0, positions, normals), std::out_of_range);
  stream.read(5, 0, positions, normals);
  EXPECT_TRUE(positions.empty());
  std::vector<double> values;
  EXPECT_THROW(stream.read_scalar(0, 0, 1, values), std::out_of_range);  // no scalars
}

// ---------------------------------------------------------------- writing

/// Equal bytes; a LAS file's creation day and year (bytes 90-93, today's date in both) may
/// differ when midnight UTC falls between the two writes.
void expect_same_file(const std::string& streamed, const std::string& written) {
  const std::string actual = without_las_date(streamed), expected = without_las_date(written);
  ASSERT_EQ(actual.size(), expected.size());
  std::size_t first = 0;
  while (first < actual.size() && actual[first] == expected[first]) ++first;
  EXPECT_EQ(first, actual.size()) << "first difference at byte " << first;
}

double sigma_of(std::uint64_t i) {
  return i == 2 ? std::numeric_limits<double>::quiet_NaN()
                : 1e-3 * static_cast<double>(i % 13) + 1e-9 * i;
}
double lattice_of(std::uint64_t i) {
  return static_cast<double>(1 + i % 5);
}

io::StreamValues values_for(const io::StreamOutputOptions& options) {
  return [options](std::uint64_t begin, std::size_t count, std::vector<double>& sigma,
                   std::vector<double>& lattice) {
    EXPECT_TRUE(sigma.empty() && lattice.empty());
    for (std::size_t i = 0; i < count; ++i) {
      sigma.push_back(sigma_of(begin + i));
      if (options.lattice) lattice.push_back(lattice_of(begin + i));
    }
  };
}

/// What `vbnoise estimate` writes today, in memory.
std::string in_memory_output(const std::filesystem::path& input, const std::filesystem::path& out,
                             const io::StreamOutputOptions& options) {
  const PointCloud cloud = io::read_point_cloud(input);
  std::vector<double> sigma, lattice;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    sigma.push_back(sigma_of(i));
    if (options.lattice) lattice.push_back(lattice_of(i));
  }
  io::write_point_cloud(out, io::estimate_output(cloud, sigma, lattice, out, options.quality));
  return read_file(out);
}

/// Header, then the records encoded last to first and placed at their offsets, then trailer.
std::string reverse_order_output(const PointStream& stream, const std::filesystem::path& out,
                                 const io::StreamOutputOptions& options) {
  const io::StreamOutputLayout layout = io::stream_output_layout(stream, out, options, 5);
  EXPECT_EQ(layout.count, stream.size());
  std::string file(layout.file_size(), '\x55');
  file.replace(0, layout.header.size(), layout.header);
  std::string records, encoded;
  for (std::uint64_t i = stream.size(); i-- > 0;) {
    stream.read_records(i, 1, records);
    const double sigma = sigma_of(i), lattice = lattice_of(i);
    io::encode_records(
        layout, i, records, {&sigma, 1},
        options.lattice ? std::span<const double>(&lattice, 1) : std::span<const double>(),
        encoded);
    EXPECT_EQ(encoded.size(), layout.record_size);
    file.replace(layout.record_offset(i), encoded.size(), encoded);
  }
  std::uint64_t at = layout.record_offset(layout.count);
  io::copy_trailer(
      layout,
      [&](std::string_view part) {
        file.replace(at, part.size(), part);
        at += part.size();
      },
      7);  // small parts: the trailer's copy is cut and joined as it is for a large one
  return file;
}

/// The layout as processes that each hold one of the ranges [cuts[i], cuts[i + 1]) make it.
io::StreamOutputLayout layout_of_ranges(const PointStream& stream, const std::filesystem::path& out,
                                        const io::StreamOutputOptions& options,
                                        const std::vector<std::uint64_t>& cuts) {
  std::vector<std::string> bounds, returns;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    bounds.push_back(io::output_bounds_tally(stream, out, options, cuts[i], cuts[i + 1], 2));
  }
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    returns.push_back(
        io::output_returns_tally(stream, out, options, bounds, cuts[i], cuts[i + 1], 2));
  }
  return io::stream_output_layout(stream, out, options, bounds, returns);
}

void expect_same_layout(const io::StreamOutputLayout& a, const io::StreamOutputLayout& b) {
  EXPECT_EQ(without_las_date(a.header), without_las_date(b.header));
  EXPECT_EQ(a.trailer_size, b.trailer_size);
  EXPECT_EQ(a.trailer_at, b.trailer_at);
  EXPECT_EQ(a.record_size, b.record_size);
  EXPECT_EQ(a.count, b.count);
}

void expect_streamed_output_as_in_memory(const std::filesystem::path& input,
                                         const std::string& extension,
                                         const io::StreamOutputOptions& options) {
  SCOPED_TRACE(input.filename().string() + " -> " + extension +
               (options.lattice ? " lattice" : "") + (options.quality ? " quality" : ""));
  const std::filesystem::path folder = input.parent_path();
  const PointStream stream(input);
  const auto memory = folder / ("memory" + extension);
  std::string expected;
  try {
    expected = in_memory_output(input, memory, options);
  } catch (const io::IoError& error) {
    // What the writers refuse (a LAS extra byte named nx is a reserved PLY name), the streamed
    // output refuses with the same message.
    EXPECT_EQ(io_error_of([&] { io::stream_output_layout(stream, memory, options); }),
              error.what());
    return;
  }
  ASSERT_FALSE(expected.empty());
  if (extension == ".ply" && input.filename().string().starts_with("ply_")) {
    EXPECT_NE(expected.find("\nobj_info a scanner, serial 42\n"), std::string::npos);
  }
  for (const std::size_t chunk : {1, 3, 1000}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    const auto out = folder / ("streamed" + extension);
    io::write_stream_output(out, stream, options, values_for(options), chunk);
    expect_same_file(read_file(out), expected);
  }
  expect_same_file(reverse_order_output(stream, folder / ("reversed" + extension), options),
                   expected);
  // Three ranges, one of them empty, as vbnoise-mpi's ranks tally them.
  const std::uint64_t n = stream.size();
  expect_same_layout(layout_of_ranges(stream, memory, options, {0, n / 3, n / 3, n}),
                     io::stream_output_layout(stream, memory, options));
}

TEST(StreamOutput, EqualsTheInMemoryWritersByteForByte) {
  TempDir dir;
  const std::vector<std::filesystem::path> paths = write_inputs(dir);
  ASSERT_EQ(paths.size(), 15u);
  for (const std::filesystem::path& input : paths) {
    for (const bool lattice : {false, true}) {
      expect_streamed_output_as_in_memory(input, ".ply", {lattice, !lattice});
      expect_streamed_output_as_in_memory(input, ".las", {lattice, false});
    }
  }
}

TEST(StreamOutput, RangesTallySignedZerosAsOnePassDoes) {
  // The bounds fold keeps one of two equal values (0.0 and -0.0) by position; folding the
  // ranges' tallies in range order keeps the same one, so the header's bytes do not depend on
  // the cut.
  TempDir dir;
  PointCloud cloud;
  const double zeros[] = {0.0, -0.0};
  for (int i = 0; i < 12; ++i) {
    cloud.positions.emplace_back(zeros[i % 2], zeros[(i / 2) % 2], i < 6 ? zeros[i % 2] : 1.0);
  }
  const auto input = dir / "zeros.ply";
  io::write_point_cloud(input, cloud);
  const PointStream stream(input);
  for (const std::string extension : {".las", ".ply"}) {
    const auto out = dir / ("out" + extension);
    const io::StreamOutputLayout whole = io::stream_output_layout(stream, out, {});
    for (std::uint64_t a = 0; a <= 12; ++a) {
      for (std::uint64_t b = a; b <= 12; ++b) {
        SCOPED_TRACE(extension + " cuts " + std::to_string(a) + " " + std::to_string(b));
        expect_same_layout(layout_of_ranges(stream, out, {}, {0, a, b, 12}), whole);
      }
    }
  }
  EXPECT_THROW(io::output_bounds_tally(stream, dir / "out.las", {}, 5, 13), std::invalid_argument);
  EXPECT_THROW(io::output_bounds_tally(stream, dir / "out.las", {}, 6, 5), std::invalid_argument);
  const std::vector<std::string> junk = {"not a tally"};
  EXPECT_THROW(io::stream_output_layout(stream, dir / "out.las", {}, junk, junk),
               std::invalid_argument);
}

TEST(StreamOutput, UppercaseExtensionsAndOtherFormats) {
  TempDir dir;
  const auto input = dir / "in.ply";
  write_text(input, ply_bytes({"p", false, true, true, false, false, false, 4}));
  expect_streamed_output_as_in_memory(input, ".LAS", {});
  const PointStream stream(input);
  const auto out = dir / "out.xyz";
  expect_io_message(io_error_of([&] { io::stream_output_layout(stream, out, {}); }), out,
                    "cannot write '.xyz' (supported: .ply .las)");
}

TEST(StreamOutput, RefusesValuesOfTheWrongSizeAndLeavesNothing) {
  TempDir dir;
  const auto input = dir / "in.las";
  write_text(input, las_bytes({"l", 2, 1, false, false, false, 9}));
  const PointStream stream(input);
  const auto out = dir / "out.las";
  const io::StreamValues short_sigma = [](std::uint64_t, std::size_t count,
                                          std::vector<double>& sigma,
                                          std::vector<double>&) { sigma.assign(count - 1, 0.5); };
  EXPECT_THROW(io::write_stream_output(out, stream, {}, short_sigma, 4), std::invalid_argument);
  const io::StreamValues no_lattice = [](std::uint64_t, std::size_t count,
                                         std::vector<double>& sigma,
                                         std::vector<double>&) { sigma.assign(count, 0.5); };
  EXPECT_THROW(io::write_stream_output(out, stream, {true, false}, no_lattice, 4),
               std::invalid_argument);
  std::vector<std::string> left;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    left.push_back(entry.path().filename().string());
  }
  EXPECT_EQ(left, std::vector<std::string>{"in.las"});
}

TEST(StreamOutput, ReadsUrbanLidarAsTheInMemoryPath) {
  const auto path = shared_file("points/urban.las");
  if (path.empty()) GTEST_SKIP() << "../shared/data/points/urban.las is absent";
  TempDir dir;
  const auto input = dir / "urban.las";
  std::filesystem::copy_file(path, input);
  expect_reads_as_read_point_cloud(input);
  for (const std::string extension : {".las", ".ply"}) {
    const io::StreamOutputOptions options{true, extension == ".ply"};
    const std::string expected = in_memory_output(input, dir / ("memory" + extension), options);
    const auto out = dir / ("streamed" + extension);
    io::write_stream_output(out, PointStream(input), options, values_for(options), 4096);
    expect_same_file(read_file(out), expected);
  }
}

// ---------------------------------------------------------------- refusals

void expect_not_streamable(const std::filesystem::path& path, const std::string& phrase) {
  SCOPED_TRACE(path.filename().string());
  EXPECT_FALSE(PointStream::streamable(path));
  expect_io_message(io_error_of([&] { PointStream stream(path); }), path, phrase);
}

TEST(PointStreamErrors, TruncatedFilesNameTheFileAndThePoint) {
  TempDir dir;
  const std::string ply = ply_bytes({"p", false, true, true, false, false, false, 10});
  const auto short_ply = dir / "short.ply";
  write_text(short_ply, ply.substr(0, ply.size() - 40));  // vertex 8 is cut (36 bytes each)
  expect_read_error(short_ply, "truncated binary body at vertex 8");
  expect_not_streamable(short_ply, "truncated binary body at vertex 8");
  const std::string las = las_bytes({"l", 2, 1, false, false, false, 6});
  const auto short_las = dir / "short.las";
  write_text(short_las, las.substr(0, las.size() - 1));
  expect_not_streamable(short_las, "truncated point data: header declares 6 points, file holds 5");

  // Cut after opening: the read names the point.
  const auto ply_path = dir / "cut.ply";
  write_text(ply_path, ply);
  const PointStream ply_stream(ply_path);
  const auto las_path = dir / "cut.las";
  write_text(las_path, las);
  const PointStream las_stream(las_path);
  std::filesystem::resize_file(ply_path, ply_stream.record_offset(7) + 5);
  std::filesystem::resize_file(las_path, las_stream.record_offset(4));
  std::vector<Eigen::Vector3d> positions, normals;
  ply_stream.read(0, 7, positions, normals);  // still whole
  expect_io_message(io_error_of([&] { ply_stream.read(5, 3, positions, normals); }), ply_path,
                    "truncated binary body at vertex 7");
  expect_io_message(io_error_of([&] { las_stream.read(0, 6, positions, normals); }), las_path,
                    "truncated point data at point 4");
  expect_io_message(io_error_of([&] { io::stream_output_layout(las_stream, dir / "o.las", {}); }),
                    las_path, "truncated point data at point 4");
}

TEST(PointStreamErrors, UnstreamableFilesSayWhy) {
  TempDir dir;
  const auto ascii = dir / "ascii.ply";
  write_text(ascii,
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             "property float z\nend_header\n1 2 3\n");
  EXPECT_EQ(io::read_point_cloud(ascii).size(), 1u);
  expect_not_streamable(ascii, "cannot read in ranges: an ascii PLY");

  std::string list =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nproperty list uchar int ids\nend_header\n";
  for (float v : {1.0f, 2.0f, 3.0f}) append_bytes(list, v);
  append_bytes(list, std::uint8_t{1});
  append_bytes(list, std::int32_t{4});
  const auto with_list = dir / "list.ply";
  write_text(with_list, list);
  EXPECT_EQ(io::read_point_cloud(with_list).size(), 1u);
  expect_not_streamable(with_list, "the vertex element has the list property ids");

  PlySpec faces_first{"f", false, true, false, false, false, false, 2};
  std::string before = ply_bytes(faces_first);
  before.replace(before.find("element vertex"), 0,
                 "element face 1\nproperty list uchar int vertex_indices\n");
  std::string face;
  append_bytes(face, std::uint8_t{3});
  for (std::int32_t c : {0, 1, 1}) append_bytes(face, c);
  before.insert(before.find("end_header\n") + 11, face);
  const auto list_before = dir / "faces_first.ply";
  write_text(list_before, before);
  EXPECT_EQ(io::read_point_cloud(list_before).size(), 2u);
  expect_not_streamable(list_before, "the element face before the vertices has a list property");
  // With no instance (PCL's "element face 0" first) it takes no bytes: streamed (it was read
  // whole, silently).
  std::string empty_faces = ply_bytes(faces_first);
  empty_faces.replace(empty_faces.find("element vertex"), 0,
                      "element face 0\nproperty list uchar int vertex_indices\n");
  const auto no_faces = dir / "no_faces_first.ply";
  write_text(no_faces, empty_faces);
  EXPECT_EQ(io::PointStream(no_faces).size(), 2u);

  const auto xyz = dir / "points.xyz";
  write_text(xyz, "1 2 3\n");
  expect_not_streamable(xyz, "cannot read in ranges: only binary PLY and uncompressed LAS");
  // An extension no reader takes says so, as read_point_cloud does (not "read whole").
  const auto unknown = dir / "points.abc";
  write_text(unknown, "hi\n");
  expect_not_streamable(unknown, "unknown extension '.abc' (supported:");
  std::string laz = las_bytes({"l", 2, 1, false, false, false, 3});
  laz[104] = static_cast<char>(laz[104] | 0x80);
  const auto laz_path = dir / "points.laz";
  write_text(laz_path, laz);
  expect_not_streamable(laz_path, "compressed LAZ is not supported");
  const auto laz_as_las = dir / "compressed.las";
  write_text(laz_as_las, laz);
  expect_not_streamable(laz_as_las, "compressed LAZ is not supported");
  expect_not_streamable(dir / "missing.ply", "no such file");
  const auto empty = dir / "empty.las";
  write_text(empty, "");
  expect_not_streamable(empty, "empty file");
  const auto no_points = dir / "none.ply";
  write_text(no_points, ply_bytes({"p", false, true, false, false, false, false, 0}));
  expect_not_streamable(no_points, "contains no points");
}

TEST(PointStreamErrors, NonFiniteCoordinatesNameTheVertex) {
  TempDir dir;
  PlySpec spec{"nan", false, false, false, true, false, false, 9};
  spec.nan_at = 6;
  const auto input = dir / "nan.ply";
  write_text(input, ply_bytes(spec));
  expect_read_error(input, "non-finite coordinate at vertex 6");
  const PointStream stream(input);  // the header is fine
  std::vector<Eigen::Vector3d> positions, normals;
  stream.read(0, 6, positions, normals);
  expect_io_message(io_error_of([&] { stream.read(4, 4, positions, normals); }), input,
                    "non-finite coordinate at vertex 6");
  expect_io_message(io_error_of([&] { io::stream_output_layout(stream, dir / "out.las", {}); }),
                    input, "non-finite coordinate at vertex 6");
  const auto out = dir / "out.ply";
  expect_io_message(
      io_error_of([&] { io::write_stream_output(out, stream, {}, values_for({}), 4); }), input,
      "non-finite coordinate at vertex 6");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(PointStream, ALoneNxIsWrittenAsTheInMemoryWriterWritesIt) {
  TempDir dir;
  // A lone nx is a scalar for the reader, and, without normals, a scalar for both writers.
  std::string bytes = ply_bytes({"p", false, true, false, false, false, false, 3});
  bytes.replace(bytes.find("end_header"), 0, "property float nx\n");
  std::string body;
  const std::size_t header_end = bytes.find("end_header\n") + 11;
  for (std::size_t i = 0; i < 3; ++i) {
    body += bytes.substr(header_end + 24 * i, 24);
    append_bytes(body, 0.5f);
  }
  bytes = bytes.substr(0, header_end) + body;
  const auto input = dir / "lone_nx.ply";
  write_text(input, bytes);
  const PointCloud cloud = io::read_point_cloud(input);
  ASSERT_FALSE(cloud.has_normals());
  const auto out = dir / "out.ply";
  const std::vector<double> sigma(3, 0.1);
  io::write_ply(out, io::estimate_output(cloud, sigma, {}, out, false));
  const std::string file = read_file(out);
  EXPECT_NE(file.find("property float nx\n"), std::string::npos);
  const PointStream stream(input);
  EXPECT_EQ(io::stream_output_layout(stream, out, {}).header,
            file.substr(0, file.find("end_header\n") + 11));
}

}  // namespace
}  // namespace vbnoise::test
