// PCD reader: files written here in all three encodings (ascii, binary, binary_compressed with a
// small LZF compressor of the test's own and hand-built LZF streams), every TYPE/SIZE pair,
// normals, extra scalars, skipped fields (COUNT > 1, `_` padding, rgb), older headers, every
// header and body error, corrupt LZF streams, and truncated or bit-flipped files (IoError, never
// a crash).
#include <bit>
#include <charconv>
#include <cmath>
#include <limits>
#include <random>

#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

using io::read_point_cloud;

// ---------------------------------------------------------------- writing PCD files

struct Field {
  std::string name;
  char type = 'F';
  int size = 4;
  int count = 1;
};

/// One value per element (COUNT values per field), in field order.
using Row = std::vector<double>;

struct PcdFile {
  std::vector<Field> fields;
  std::vector<Row> rows;
  std::string data = "ascii";
  std::size_t width = 0;  // 0: rows.size()
  std::size_t height = 1;
};

std::string number_text(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string header_text(const PcdFile& file) {
  std::string fields = "FIELDS", sizes = "SIZE", types = "TYPE", counts = "COUNT";
  for (const Field& field : file.fields) {
    // Appended piecewise: GCC 12 warns (-Wrestrict, a false positive) on " " + to_string().
    fields.append(" ").append(field.name);
    sizes.append(" ").append(std::to_string(field.size));
    types.append(" ").append(1, field.type);
    counts.append(" ").append(std::to_string(field.count));
  }
  const std::size_t width = file.width == 0 ? file.rows.size() : file.width;
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n" + fields + "\n" + sizes +
         "\n" + types + "\n" + counts + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " +
         std::to_string(file.height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(file.rows.size()) + "\nDATA " + file.data + "\n";
}

void append_value(std::string& out, double value, const Field& field) {
  switch (field.type) {
    case 'I':
      if (field.size == 1) append_bytes(out, static_cast<std::int8_t>(value));
      if (field.size == 2) append_bytes(out, static_cast<std::int16_t>(value));
      if (field.size == 4) append_bytes(out, static_cast<std::int32_t>(value));
      if (field.size == 8) append_bytes(out, static_cast<std::int64_t>(value));
      break;
    case 'U':
      if (field.size == 1) append_bytes(out, static_cast<std::uint8_t>(value));
      if (field.size == 2) append_bytes(out, static_cast<std::uint16_t>(value));
      if (field.size == 4) append_bytes(out, static_cast<std::uint32_t>(value));
      if (field.size == 8) append_bytes(out, static_cast<std::uint64_t>(value));
      break;
    default:
      if (field.size == 4) append_bytes(out, static_cast<float>(value));
      if (field.size == 8) append_bytes(out, value);
      break;
  }
}

/// The file's points as PCL lays them out for binary_compressed: each non-`_` field's values for
/// all points in turn.
std::string column_major(const PcdFile& file) {
  std::string out;
  std::size_t first = 0;
  for (const Field& field : file.fields) {
    if (field.name != "_") {
      for (const Row& row : file.rows) {
        for (int k = 0; k < field.count; ++k) append_value(out, row.at(first + k), field);
      }
    }
    first += static_cast<std::size_t>(field.count);
  }
  return out;
}

/// A plain LZF compressor (greedy, longest match in an 8 KiB window, brute force): literal runs
/// of up to 32 bytes, back-references of 3 to 264 bytes, overlapping ones included.
std::string lzf_compress(const std::string& in) {
  std::string out;
  std::string literal;
  const auto flush = [&] {
    for (std::size_t at = 0; at < literal.size(); at += 32) {
      const std::size_t run = std::min<std::size_t>(32, literal.size() - at);
      out += static_cast<char>(run - 1);
      out.append(literal, at, run);
    }
    literal.clear();
  };
  std::size_t i = 0;
  while (i < in.size()) {
    std::size_t best_length = 0;
    std::size_t best_distance = 0;
    const std::size_t max_length = std::min<std::size_t>(264, in.size() - i);
    for (std::size_t distance = 1; distance <= std::min<std::size_t>(8192, i); ++distance) {
      std::size_t length = 0;
      while (length < max_length && in[i + length] == in[i + length - distance]) ++length;
      if (length > best_length) {
        best_length = length;
        best_distance = distance;
      }
    }
    if (best_length >= 3) {
      flush();
      const std::size_t length = best_length - 2;
      const std::size_t offset = best_distance - 1;
      if (length < 7) {
        out += static_cast<char>((length << 5) | (offset >> 8));
      } else {
        out += static_cast<char>((7 << 5) | (offset >> 8));
        out += static_cast<char>(length - 7);
      }
      out += static_cast<char>(offset & 0xFF);
      i += best_length;
    } else {
      literal += in[i++];
    }
  }
  flush();
  return out;
}

/// The binary_compressed body: compressed size, uncompressed size, the LZF stream.
std::string compressed_body(const std::string& stream, std::size_t uncompressed) {
  std::string out;
  append_bytes(out, static_cast<std::uint32_t>(stream.size()));
  append_bytes(out, static_cast<std::uint32_t>(uncompressed));
  return out + stream;
}

std::string pcd_bytes(const PcdFile& file) {
  std::string out = header_text(file);
  if (file.data == "ascii") {
    for (const Row& row : file.rows) {
      for (std::size_t i = 0; i < row.size(); ++i) {
        if (i > 0) out += ' ';
        out += number_text(row[i]);
      }
      out += "\n";
    }
  } else if (file.data == "binary") {
    for (const Row& row : file.rows) {
      std::size_t first = 0;
      for (const Field& field : file.fields) {
        for (int k = 0; k < field.count; ++k) append_value(out, row.at(first + k), field);
        first += static_cast<std::size_t>(field.count);
      }
    }
  } else {
    const std::string raw = column_major(file);
    out += compressed_body(lzf_compress(raw), raw.size());
  }
  return out;
}

PointCloud read_bytes(const std::string& bytes, const std::string& name = "cloud.pcd") {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, bytes);
  return read_point_cloud(path);
}

/// For the loops over many variants of one file: one folder, the file rewritten each time.
class Rewriter {
 public:
  PointCloud read(const std::string& bytes) {
    write_text(path_, bytes);
    return read_point_cloud(path_);
  }

 private:
  TempDir dir_;
  std::filesystem::path path_ = dir_ / "cloud.pcd";
};

void expect_pcd_error(const std::string& bytes, const std::string& phrase,
                      const std::string& name = "bad.pcd") {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, bytes);
  expect_read_error(path, phrase);
}

const std::vector<std::string> kEncodings = {"ascii", "binary", "binary_compressed"};

// ---------------------------------------------------------------- types and encodings

struct TypeCase {
  char type;
  int size;
  std::vector<double> values;  // exactly representable in the type (and as a double)
  ScalarType kept;             // the scalar's type in memory and in the outputs
};

std::vector<TypeCase> type_cases() {
  return {
      {'I', 1, {-128, 127, 0, -1}, ScalarType::int8},
      {'I', 2, {-32768, 32767, 5, -300}, ScalarType::int16},
      {'I', 4, {-2147483648.0, 2147483647.0, 0, 123456}, ScalarType::int32},
      {'I', 8, {-4611686018427387904.0, 9007199254740992.0, 7, -1}, ScalarType::float64},
      {'U', 1, {0, 255, 17, 128}, ScalarType::uint8},
      {'U', 2, {0, 65535, 1000, 32768}, ScalarType::uint16},
      {'U', 4, {0, 4294967295.0, 65536, 3}, ScalarType::uint32},
      {'U', 8, {0, 9223372036854775808.0, 12345, 1}, ScalarType::float64},
      {'F',
       4,
       {0.5, static_cast<double>(3.1415927f), static_cast<double>(-1.5e-3f), 1e30f},
       ScalarType::float32},
      {'F', 8, {0.1, -1e300, 2.5e-300, 123456.789}, ScalarType::float64},
  };
}

struct TypeParam {
  TypeCase type;
  std::string data;
};

class PcdTypes : public ::testing::TestWithParam<TypeParam> {};

TEST_P(PcdTypes, DecodesEveryValue) {
  const TypeCase& type = GetParam().type;
  PcdFile file;
  file.data = GetParam().data;
  for (const char* name : {"x", "y", "z", "v"}) file.fields.push_back({name, type.type, type.size});
  const std::size_t n = type.values.size();
  for (std::size_t i = 0; i < n; ++i) {
    file.rows.push_back(
        {type.values[i], type.values[(i + 1) % n], type.values[(i + 2) % n], type.values[i]});
  }
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_EQ(cloud.size(), n);
  EXPECT_FALSE(cloud.has_normals());
  ASSERT_EQ(cloud.scalars.size(), 1u);
  EXPECT_EQ(cloud.scalars[0].name, "v");
  // Its own type (every PCD scalar was float32: a double timestamp lost its seconds' fractions).
  EXPECT_EQ(cloud.scalars[0].type, type.kept);
  for (std::size_t i = 0; i < n; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(cloud.positions[i],
              Eigen::Vector3d(type.values[i], type.values[(i + 1) % n], type.values[(i + 2) % n]));
    EXPECT_EQ(cloud.scalars[0].values[i], type.values[i]);
  }
}

std::vector<TypeParam> type_params() {
  std::vector<TypeParam> params;
  for (const TypeCase& type : type_cases()) {
    for (const std::string& data : kEncodings) params.push_back({type, data});
  }
  return params;
}

INSTANTIATE_TEST_SUITE_P(AllTypes, PcdTypes, ::testing::ValuesIn(type_params()),
                         [](const auto& info) {
                           return std::string(1, info.param.type.type) +
                                  std::to_string(info.param.type.size) + "_" + info.param.data;
                         });

// ---------------------------------------------------------------- fields

/// A packed colour as PCL's PointXYZRGB holds it: red 10, green 20, blue 30 in a float's bits.
const double kPackedRgb = std::bit_cast<float>(std::uint32_t{0x000A141E});

/// PCL's PointXYZRGBNormal-like layout with an FPFH-like histogram and padding.
PcdFile rich_file(const std::string& data) {
  PcdFile file;
  file.data = data;
  file.fields = {{"x"},
                 {"y"},
                 {"z"},
                 {"_", 'U', 1, 4},
                 {"rgb", 'F', 4},
                 {"normal_x"},
                 {"normal_y"},
                 {"normal_z"},
                 {"curvature"},
                 {"fpfh", 'F', 4, 3},
                 {"intensity", 'U', 2},
                 {"label", 'U', 4}};
  for (int i = 0; i < 40; ++i) {
    const double t = i * 0.25;
    file.rows.push_back({t, -t, 2.0 * t,                  // x y z
                         0, 0, 0, 0,                      // padding
                         kPackedRgb,                      // rgb
                         0.0, 0.6, -0.8,                  // normal
                         i * 0.125,                       // curvature
                         1.5, static_cast<double>(i), 3,  // fpfh
                         static_cast<double>(100 + i), static_cast<double>(i % 3)});
  }
  return file;
}

class PcdEncodings : public ::testing::TestWithParam<std::string> {};

TEST_P(PcdEncodings, NormalsScalarsAndSkippedFields) {
  const PcdFile file = rich_file(GetParam());
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_EQ(cloud.size(), 40u);
  ASSERT_TRUE(cloud.has_normals());
  ASSERT_EQ(cloud.scalars.size(), 6u);  // rgb unpacked; no fpfh, no padding
  EXPECT_EQ(cloud.scalars[0].name, "red");
  EXPECT_EQ(cloud.scalars[2].name, "blue");
  EXPECT_EQ(cloud.scalars[3].name, "curvature");
  EXPECT_EQ(cloud.scalars[4].name, "intensity");
  EXPECT_EQ(cloud.scalars[5].name, "label");
  EXPECT_EQ(cloud.scalars[1].type, ScalarType::uint8);
  for (std::size_t i = 0; i < 40; ++i) {
    SCOPED_TRACE(i);
    const double t = static_cast<double>(i) * 0.25;
    EXPECT_EQ(cloud.positions[i], Eigen::Vector3d(t, -t, 2.0 * t));
    if (GetParam() == "ascii") {
      EXPECT_EQ(cloud.normals[i], Eigen::Vector3d(0.0, 0.6, -0.8));
    } else {
      EXPECT_EQ(cloud.normals[i],
                Eigen::Vector3d(0.0, static_cast<double>(0.6f), static_cast<double>(-0.8f)));
    }
    EXPECT_EQ(cloud.scalars[0].values[i], 10);
    EXPECT_EQ(cloud.scalars[1].values[i], 20);
    EXPECT_EQ(cloud.scalars[2].values[i], 30);
    EXPECT_EQ(cloud.scalars[3].values[i], static_cast<double>(i) * 0.125);
    EXPECT_EQ(cloud.scalars[4].values[i], 100.0 + static_cast<double>(i));
    EXPECT_EQ(cloud.scalars[5].values[i], static_cast<double>(i % 3));
  }
}

TEST_P(PcdEncodings, PackedColoursAreUnpacked) {
  // PCL's PointXYZRGBA: rgba U4, alpha in the top byte (it was dropped, with rgb).
  PcdFile file;
  file.data = GetParam();
  file.fields = {{"x"}, {"y"}, {"z"}, {"rgba", 'U', 4}};
  file.rows = {{1, 2, 3, static_cast<double>(0xFF0A141Eu)}, {4, 5, 6, 0}};
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_EQ(cloud.scalars.size(), 4u);
  EXPECT_EQ(cloud.find_scalar("red")->values, (std::vector<double>{10, 0}));
  EXPECT_EQ(cloud.find_scalar("blue")->values, (std::vector<double>{30, 0}));
  EXPECT_EQ(cloud.find_scalar("alpha")->values, (std::vector<double>{255, 0}));
  // A field already named red keeps its name; rgb is then skipped.
  file.fields = {{"x"}, {"y"}, {"z"}, {"rgb", 'U', 4}, {"red", 'U', 1}};
  file.rows = {{1, 2, 3, 7, 9}};
  const PointCloud named = read_bytes(pcd_bytes(file));
  ASSERT_EQ(named.scalars.size(), 1u);
  EXPECT_EQ(named.scalars[0].values, (std::vector<double>{9}));
  // rgb and rgba both: the first gives the channels (both gave red twice).
  file.fields = {{"x"}, {"y"}, {"z"}, {"rgb", 'U', 4}, {"rgba", 'U', 4}};
  file.rows = {{1, 2, 3, static_cast<double>(0x00100000u), static_cast<double>(0xFF500000u)}};
  const PointCloud both = read_bytes(pcd_bytes(file));
  ASSERT_EQ(both.scalars.size(), 3u);
  EXPECT_EQ(both.find_scalar("red")->values, (std::vector<double>{16}));
}

TEST_P(PcdEncodings, PartialNormalsAreScalars) {
  PcdFile file;
  file.data = GetParam();
  file.fields = {{"x"}, {"y"}, {"z"}, {"normal_x"}, {"normal_z"}};
  file.rows = {{1, 2, 3, 0.5, -0.25}};
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  EXPECT_FALSE(cloud.has_normals());
  ASSERT_EQ(cloud.scalars.size(), 2u);
  EXPECT_EQ(cloud.scalars[0].name, "normal_x");
  EXPECT_EQ(cloud.scalars[1].values[0], -0.25);
}

TEST_P(PcdEncodings, FieldsInAnyOrder) {
  PcdFile file;
  file.data = GetParam();
  file.fields = {{"intensity"}, {"z", 'F', 8}, {"x", 'I', 2}, {"y", 'U', 1}};
  file.rows = {{7, 0.125, -3, 200}, {8, -1.0, 4, 0}};
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(-3, 200, 0.125));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 0, -1.0));
  EXPECT_EQ(cloud.find_scalar("intensity")->values, (std::vector<double>{7, 8}));
}

TEST_P(PcdEncodings, OrganizedCloud) {
  PcdFile file;
  file.data = GetParam();
  file.fields = {{"x"}, {"y"}, {"z"}};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) file.rows.push_back({double(c), double(r), 1.0});
  }
  file.width = 4;
  file.height = 3;
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_EQ(cloud.size(), 12u);
  EXPECT_EQ(cloud.positions[6], Eigen::Vector3d(2, 1, 1));
}

TEST_P(PcdEncodings, NanPixelIsAnErrorWithAdvice) {
  PcdFile file;
  file.data = GetParam();
  file.fields = {{"x"}, {"y"}, {"z"}};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  file.rows = {{0, 0, 1}, {1, 0, 1}, {nan, nan, nan}, {1, 1, 1}};
  file.width = 2;
  file.height = 2;
  expect_pcd_error(pcd_bytes(file), "non-finite coordinate at point 2 (organized PCD clouds");
  expect_pcd_error(pcd_bytes(file), "removeNaNFromPointCloud");
}

TEST_P(PcdEncodings, NanNormalsAndScalarsPassThrough) {
  PcdFile file;
  file.data = GetParam();
  file.fields = {{"x"}, {"y"}, {"z"}, {"normal_x"}, {"normal_y"}, {"normal_z"}, {"curvature"}};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  file.rows = {{1, 2, 3, nan, nan, nan, nan}};
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_TRUE(std::isnan(cloud.normals[0].x()));
  EXPECT_TRUE(std::isnan(cloud.scalars[0].values[0]));
}

TEST_P(PcdEncodings, DoubleNormalsAreMarkedDouble) {
  // The writers keep F 8 normals double; F 4 ones float.
  for (const int size : {8, 4}) {
    PcdFile file;
    file.data = GetParam();
    file.fields = {{"x"}, {"y"}, {"z"}, {"normal_x", 'F', size}, {"normal_y"}, {"normal_z"}};
    file.rows = {{1, 2, 3, 0.1, 0.2, 0.9746794344808963}};
    const PointCloud cloud = read_bytes(pcd_bytes(file));
    ASSERT_TRUE(cloud.has_normals());
    EXPECT_EQ(cloud.double_normals, size == 8) << GetParam();
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, PcdEncodings, ::testing::ValuesIn(kEncodings),
                         [](const auto& info) { return info.param; });

// ---------------------------------------------------------------- headers

TEST(PcdReader, OlderHeadersCrlfAndComments) {
  // v.6: no VERSION, no VIEWPOINT; CRLF line ends; comments and blank lines.
  const std::string v6 =
      "# .PCD v.6 - Point Cloud Data file format\r\n"
      "FIELDS x y z\r\nSIZE 4 4 8\r\n\r\n# a comment\r\nTYPE F F F\r\nWIDTH 2\r\nHEIGHT 1\r\n"
      "POINTS 2\r\nDATA ascii\r\n1 2 3\r\n\r\n4 5 6.5\r\n";
  PointCloud cloud = read_bytes(v6);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 5, 6.5));
  // v.5: COLUMNS, no SIZE/TYPE (F4), no WIDTH/HEIGHT (POINTS x 1), lowercase keywords.
  std::string v5 = "VERSION .5\ncolumns x y z intensity\npoints 2\ndata binary\n";
  for (float value : {1.0f, 2.0f, 3.0f, 9.0f, -1.0f, -2.0f, -3.0f, 8.0f}) append_bytes(v5, value);
  cloud = read_bytes(v5);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(-1, -2, -3));
  EXPECT_EQ(cloud.find_scalar("intensity")->values[1], 8.0);
  // Keywords in any order, VERSION .7 without the leading zero.
  const std::string shuffled =
      "VERSION .7\nPOINTS 1\nTYPE F F F\nFIELDS x y z\nSIZE 4 4 4\nHEIGHT 1\nWIDTH 1\n"
      "DATA ascii\n0.5 +1 -2e3\n";
  cloud = read_bytes(shuffled);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(0.5, 1, -2000));
}

TEST(PcdReader, AsciiPackedColoursAsPclWritesThem) {
  // PCL writes an rgb float's bits as the uint32 (alpha 255 makes the float a NaN); signed too.
  const std::string header =
      "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\n"
      "HEIGHT 1\nPOINTS 2\nDATA ascii\n";
  const PointCloud cloud = read_bytes(header + "1 2 3 4278850590\n4 5 6 -16116706\n");
  EXPECT_EQ(cloud.find_scalar("red")->values, (std::vector<double>{10, 10}));
  EXPECT_EQ(cloud.find_scalar("green")->values, (std::vector<double>{20, 20}));
  EXPECT_EQ(cloud.find_scalar("alpha"), nullptr);  // rgb: three channels
  expect_pcd_error(header + "1 2 3 red\n4 5 6 0\n", "non-number 'red' for field 'rgb'");
}

TEST(PcdReader, BinaryTrailingBytesIgnoredAndUppercaseExtension) {
  PcdFile file;
  file.data = "binary";
  file.fields = {{"x"}, {"y"}, {"z"}};
  file.rows = {{1, 2, 3}};
  const PointCloud cloud = read_bytes(pcd_bytes(file) + "junk", "SCAN.PCD");
  ASSERT_EQ(cloud.size(), 1u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1, 2, 3));
}

TEST(PcdReader, NotAMesh) {
  TempDir dir;
  write_text(dir / "cloud.pcd", "FIELDS x y z\nPOINTS 1\nDATA ascii\n1 2 3\n");
  expect_mesh_error(dir / "cloud.pcd", "cannot read a mesh from '.pcd'");
}

// ---------------------------------------------------------------- LZF streams

/// Header for U1 x y z with `points` points, binary_compressed.
std::string u1_header(std::size_t points) {
  const std::string n = std::to_string(points);
  return "VERSION 0.7\nFIELDS x y z\nSIZE 1 1 1\nTYPE U U U\nCOUNT 1 1 1\nWIDTH " + n +
         "\nHEIGHT 1\nPOINTS " + n + "\nDATA binary_compressed\n";
}

TEST(PcdLzf, HandBuiltLiteralAndBackReference) {
  // Columns x = {1, 2}, y = {1, 2}, z = {1, 2}: a literal run "01 02", then a back-reference of
  // length 4 at distance 2 (ctrl (4-2)<<5 = 0x40, offset byte 2-1 = 1), overlapping itself.
  const std::string stream("\x01\x01\x02\x40\x01", 5);
  const PointCloud cloud = read_bytes(u1_header(2) + compressed_body(stream, 6));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(2, 2, 2));
}

TEST(PcdLzf, HandBuiltLongBackReference) {
  // 30 bytes of 5: a one-byte literal, then length 29 at distance 1: ctrl 7<<5 = 0xE0, extra
  // length byte 29-2-7 = 20, offset byte 0.
  const std::string stream("\x00\x05\xE0\x14\x00", 5);
  const PointCloud cloud = read_bytes(u1_header(10) + compressed_body(stream, 30));
  ASSERT_EQ(cloud.size(), 10u);
  for (const Eigen::Vector3d& p : cloud.positions) EXPECT_EQ(p, Eigen::Vector3d(5, 5, 5));
}

TEST(PcdLzf, CompressorUsesBackReferencesAndDecodes) {
  // Repetitive columns (constant z, slowly varying x) so that the stream has long and far
  // back-references as well as literals.
  PcdFile file;
  file.data = "binary_compressed";
  file.fields = {{"x"}, {"y", 'F', 8}, {"z", 'U', 2}, {"_", 'U', 1, 4}, {"w", 'I', 4}};
  for (int i = 0; i < 500; ++i) {
    file.rows.push_back({std::floor(i / 50.0), i * 0.001, 7, 0, 0, 0, 0, double(i % 7 - 3)});
  }
  const std::string raw = column_major(file);
  EXPECT_EQ(raw.size(), 500u * (4 + 8 + 2 + 4));  // no padding bytes
  EXPECT_LT(lzf_compress(raw).size(), raw.size() / 2);
  const PointCloud cloud = read_bytes(pcd_bytes(file));
  ASSERT_EQ(cloud.size(), 500u);
  for (std::size_t i = 0; i < 500; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(cloud.positions[i], Eigen::Vector3d(std::floor(static_cast<double>(i) / 50.0),
                                                  static_cast<double>(i) * 0.001, 7));
    EXPECT_EQ(cloud.scalars[0].values[i], static_cast<double>(static_cast<int>(i % 7) - 3));
  }
}

TEST(PcdLzf, CorruptStreamsAreErrors) {
  const auto expect_stream_error = [](const std::string& stream, std::size_t uncompressed,
                                      const std::string& phrase) {
    SCOPED_TRACE(phrase);
    expect_pcd_error(u1_header(2) + compressed_body(stream, uncompressed), phrase);
  };
  using namespace std::string_literals;
  // liblzf (lzf_decompress) tells two kinds of corruption apart, EINVAL and E2BIG.
  const std::string corrupt = "bad LZF stream: corrupt data";
  // Back-reference 5 bytes back after one decoded byte.
  expect_stream_error("\x00\x01\x20\x04"s, 6, corrupt);
  // Back-reference at distance 1 without any output at all.
  expect_stream_error("\x20\x00"s, 6, corrupt);
  // Length 9 after two bytes: past the 6-byte output.
  expect_stream_error("\x01\x01\x02\xE0\x00\x00"s, 6,
                      "bad LZF stream: it expands past the uncompressed size 6");
  // Literal run longer than the output.
  expect_stream_error("\x06\x01\x02\x03\x04\x05\x06\x07"s, 6, "expands past the uncompressed size");
  // Literal run of 6 with only 2 bytes left in the stream.
  expect_stream_error("\x05\x01\x02"s, 6, corrupt);
  // Back-reference missing its offset byte, or its extra length byte.
  expect_stream_error("\x01\x01\x02\x40"s, 6, corrupt);
  expect_stream_error("\x01\x01\x02\xE0"s, 6, corrupt);
  // Stream ends early.
  expect_stream_error("\x01\x01\x02"s, 6, "stream ends after 2 of 6 uncompressed bytes");
  // Sizes in the 8-byte prefix.
  expect_stream_error("\x01\x01\x02\x40\x01"s, 7, "uncompressed size 7 does not match 2 points");
  expect_pcd_error(u1_header(2) + compressed_body("\x01\x01\x02\x40\x01"s, 6).substr(0, 10),
                   "truncated binary_compressed body: compressed size 5, 2 bytes present");
  expect_pcd_error(u1_header(2) + "\x05\x00"s, "truncated binary_compressed body");
  expect_pcd_error(u1_header(1000) + compressed_body("\x00\x01"s, 3000),
                   "bad LZF stream: 2 compressed bytes cannot expand to 3000");
}

TEST(PcdLzf, RandomCorruptionNeverCrashes) {
  PcdFile file = rich_file("binary_compressed");
  const std::string good = pcd_bytes(file);
  const std::size_t body = header_text(file).size();
  std::mt19937 random(7);
  Rewriter rewriter;
  std::size_t errors = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string bad = good;
    const int flips = 1 + trial % 4;
    for (int f = 0; f < flips; ++f) {
      std::uniform_int_distribution<std::size_t> at(body + 8, bad.size() - 1);
      bad[at(random)] = static_cast<char>(random());
    }
    try {
      rewriter.read(bad);
    } catch (const io::IoError& error) {
      EXPECT_THAT(error.what(), ::testing::HasSubstr("cloud.pcd: "));
      ++errors;
    }
  }
  EXPECT_GT(errors, 0u);
}

TEST(PcdReader, EveryTruncationIsAnErrorOrAPrefixCloud) {
  for (const std::string& data : kEncodings) {
    SCOPED_TRACE(data);
    PcdFile file = rich_file(data);
    file.rows.resize(5);
    const std::string good = pcd_bytes(file);
    Rewriter rewriter;
    for (std::size_t length = 1; length < good.size(); ++length) {
      try {
        const PointCloud cloud = rewriter.read(good.substr(0, length));
        // Only an ascii file cut inside its last value's digits can still read.
        EXPECT_EQ(data, "ascii") << length;
        EXPECT_EQ(cloud.size(), 5u);
      } catch (const io::IoError&) {
      }
    }
  }
}

// ---------------------------------------------------------------- errors

const std::string kXyzHead = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
const std::string kOnePoint = "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n";

TEST(PcdErrors, MissingHeaderKeys) {
  expect_pcd_error("VERSION 0.7\nSIZE 4\nTYPE F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1\n",
                   "missing FIELDS line");
  expect_pcd_error(kXyzHead + "WIDTH 1\nHEIGHT 1\nPOINTS 1\n1 2 3\n",
                   "line 9: unknown header keyword '1'");
  expect_pcd_error(kXyzHead + "WIDTH 1\nHEIGHT 1\nPOINTS 1\n", "missing DATA line");
  expect_pcd_error(kXyzHead + "WIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n", "missing POINTS line");
  expect_pcd_error(kXyzHead + "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
                   "HEIGHT without WIDTH in the PCD header");
  // VERSION 0.7 requires SIZE and TYPE; an older header must have both or neither.
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nTYPE F F F\n" + kOnePoint, "missing SIZE line");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\n" + kOnePoint, "missing SIZE line");
  expect_pcd_error("FIELDS x y z\nSIZE 4 4 4\n" + kOnePoint, "missing TYPE line");
}

TEST(Pcd, WidthAndHeightAreOptionalAsPclReadsThem) {
  // PCL's readHeader ignores VERSION: without WIDTH and HEIGHT a 0.7 cloud is POINTS x 1, and
  // without HEIGHT one row. They had been refused for VERSION 0.7.
  PointCloud cloud = read_bytes(kXyzHead + "POINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 5, 6));
  cloud = read_bytes(kXyzHead + "WIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n");
  EXPECT_EQ(cloud.size(), 2u);
  expect_pcd_error(kXyzHead + "WIDTH 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
                   "POINTS 2 does not match WIDTH 1 x HEIGHT 1");
}

TEST(PcdErrors, FieldsDisagree) {
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\n" + kOnePoint,
                   "line 3: SIZE has 2 values but FIELDS has 3");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F F\n" + kOnePoint,
                   "TYPE has 4 values but FIELDS has 3");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1\n" + kOnePoint,
                   "COUNT has 2 values but FIELDS has 3");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\n" + kOnePoint,
                   "bad COUNT '0' for field 'y'");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 four 4\nTYPE F F F\n" + kOnePoint,
                   "bad SIZE 'four' for field 'y'");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F Q F\n" + kOnePoint,
                   "unknown TYPE 'Q' for field 'y' (I, U or F)");
  expect_pcd_error("VERSION 0.7\nFIELDS\nSIZE\nTYPE\n" + kOnePoint, "FIELDS lists no fields");
}

TEST(PcdErrors, UnsupportedTypeSize) {
  for (const std::string pair : {"F 2", "F 1", "I 3", "U 16", "F 16"}) {
    const std::string type(1, pair[0]);
    const std::string size = pair.substr(2);
    SCOPED_TRACE(pair);
    expect_pcd_error(
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 " + size + " 4\nTYPE F " + type + " F\n" + kOnePoint,
        "unsupported TYPE/SIZE " + type + size + " for field 'y'");
  }
}

TEST(PcdErrors, RequiredFields) {
  expect_pcd_error("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\n" + kOnePoint,
                   "missing field 'z' (x, y and z are required)");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 2\n" + kOnePoint,
                   "field z has COUNT 2");
  expect_pcd_error("VERSION 0.7\nFIELDS x y z y\nSIZE 4 4 4 4\nTYPE F F F F\n" + kOnePoint,
                   "repeated field 'y'");
  // rgb, `_` and arrays never stand in for a coordinate.
  expect_pcd_error("VERSION 0.7\nFIELDS x y rgb\nSIZE 4 4 4\nTYPE F F F\n" + kOnePoint,
                   "missing field 'z'");
}

TEST(PcdErrors, HeaderValues) {
  expect_pcd_error(kXyzHead + "WIDTH 2\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
                   "POINTS 1 does not match WIDTH 2 x HEIGHT 1");
  expect_pcd_error(kXyzHead + "WIDTH 640\nHEIGHT 480\nPOINTS 1000\nDATA ascii\n1 2 3\n",
                   "POINTS 1000 does not match WIDTH 640 x HEIGHT 480");
  expect_pcd_error(kXyzHead + "WIDTH 4294967296\nHEIGHT 4294967296\nPOINTS 0\nDATA ascii\n",
                   "does not match WIDTH");
  expect_pcd_error(kXyzHead + "WIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n", "contains no points");
  expect_pcd_error(kXyzHead + "WIDTH -1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
                   "bad WIDTH value '-1'");
  expect_pcd_error(kXyzHead + "WIDTH 1 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
                   "WIDTH takes one value, found 2");
  expect_pcd_error(kXyzHead + kOnePoint.substr(0, 26) + "DATA binary_lzf\n",
                   "unsupported DATA 'binary_lzf'");
  expect_pcd_error("VERSION 1.0\nFIELDS x y z\n" + kOnePoint, "unsupported VERSION '1.0'");
  expect_pcd_error(kXyzHead + "FIELDS x y z\n" + kOnePoint,
                   "line 6: repeated FIELDS (first on line 2)");
  expect_pcd_error("ply\nformat ascii 1.0\n", "line 1: unknown header keyword 'ply'");
  expect_pcd_error(kXyzHead + "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n", "truncated ascii body");
}

TEST(PcdErrors, AsciiBody) {
  const std::string head = kXyzHead + "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n";
  expect_pcd_error(head + "1 2 3\n4 5 x6\n7 8 9\n",
                   "line 11: point 1: non-number 'x6' for field 'z'");
  expect_pcd_error(head + "1 2 3\n4 5\n7 8 9\n", "line 11: point 1: expected 3 values, found 2");
  expect_pcd_error(head + "1 2 3\n4 5 6\n", "truncated ascii body: POINTS is 3, found 2 points");
  expect_pcd_error(head + "1 2 3\n4 5 6\n7 8 9\n\n10 11 12\n",
                   "line 14: data after the last of the 3 points");
  expect_pcd_error(head + "1 2 3\n4 5 6\n7 inf 9\n", "non-finite coordinate at point 2");
  // An integer field's value must be one: clamped by the outputs and wrapped by numpy before.
  const std::string u1 =
      "FIELDS x y z i\nSIZE 4 4 4 1\nTYPE F F F U\nPOINTS 2\nDATA ascii\n1 2 3 255\n";
  expect_pcd_error(u1 + "4 5 6 300.7\n", "line 7: point 1: 300.7 for field 'i' is no U1 value");
  expect_pcd_error(u1 + "4 5 6 -1\n", "is no U1 value");
  expect_pcd_error(u1 + "4 5 6 2.5\n", "is no U1 value");
  // A skipped field's values are counted, not parsed.
  const PointCloud cloud = read_bytes(
      "FIELDS x y z _ h\nSIZE 4 4 4 4 4\nTYPE F F F F F\nCOUNT 1 1 1 1 2\nPOINTS 1\n"
      "DATA ascii\n1 2 3 padding a b\n");
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(cloud.scalars.empty());
}

TEST(PcdErrors, TruncatedBinaryBody) {
  PcdFile file;
  file.data = "binary";
  file.fields = {{"x"}, {"y"}, {"z", 'F', 8}};
  file.rows = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
  const std::string bytes = pcd_bytes(file);
  expect_pcd_error(bytes.substr(0, bytes.size() - 1),
                   "truncated binary body at point 2: 3 points of 16 bytes, 47 bytes present");
  expect_pcd_error(header_text(file), "truncated binary body at point 0");
}

TEST(PcdErrors, HugeCountsAreRefusedNotAllocated) {
  expect_pcd_error(
      "FIELDS x y z h\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 18446744073709551615\nPOINTS 1\n"
      "DATA binary\n",
      "COUNT 18446744073709551615 of field 'h' is too large");
  expect_pcd_error(kXyzHead +
                       "WIDTH 4000000000\nHEIGHT 4000000000\nPOINTS 16000000000000000000\n"
                       "DATA binary\n\x01\x02",
                   "truncated binary body");
  expect_pcd_error(kXyzHead + "WIDTH 100000000\nHEIGHT 1\nPOINTS 100000000\nDATA ascii\n1 2 3\n",
                   "truncated ascii body");
}

}  // namespace
}  // namespace vbnoise::test
