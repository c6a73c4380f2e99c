// LAS reader: synthetic files written here byte by byte (versions 1.0-1.4, formats 0, 1, 3, 6,
// 7, 10, VLRs, extra bytes, the 1.4 64-bit count), every header error, and urban.las if present.
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

using io::read_point_cloud;

struct LasPoint {
  std::int32_t x, y, z;
  std::uint16_t intensity;
  int return_number;
  int number_of_returns;
  int classification;
};

struct LasFile {
  int minor = 2;
  int format = 3;
  std::size_t extra_bytes = 0;  // per record, after the format's fields
  bool with_vlr = false;
  std::uint8_t format_flags = 0;  // OR-ed into the format byte (LAZ sets 0x80)
  std::array<double, 3> scale = {0.01, 0.01, 0.001};
  std::array<double, 3> offset = {550000.0, 4200000.0, 10.0};
  std::vector<LasPoint> points;
};

constexpr std::size_t kMinRecord[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

std::size_t header_size(int minor) {
  return minor <= 2 ? 227 : minor == 3 ? 235 : 375;
}

void append_zeros(std::string& out, std::size_t count) {
  out.append(count, '\0');
}

void append_vlr(std::string& out) {
  append_bytes(out, std::uint16_t{0});  // reserved
  std::string user = "vbnoise-test";
  user.resize(16, '\0');
  out += user;
  append_bytes(out, std::uint16_t{42});  // record id
  append_bytes(out, std::uint16_t{10});  // payload length
  append_zeros(out, 32);                 // description
  out.append(10, 'V');
}

std::string header_bytes(const LasFile& file, std::size_t vlr_size) {
  const std::size_t size = header_size(file.minor);
  const std::size_t record = kMinRecord[file.format] + file.extra_bytes;
  std::string out = "LASF";
  append_zeros(out, 4 + 16);  // file source id, global encoding, project GUID
  out += static_cast<char>(1);
  out += static_cast<char>(file.minor);
  out += std::string(32, 'S') + std::string(32, 'G');  // system id, generating software
  append_bytes(out, std::uint16_t{100});               // creation day
  append_bytes(out, std::uint16_t{2024});              // creation year
  append_bytes(out, static_cast<std::uint16_t>(size));
  append_bytes(out, static_cast<std::uint32_t>(size + vlr_size));
  append_bytes(out, std::uint32_t{file.with_vlr ? 1u : 0u});
  out += static_cast<char>(file.format | file.format_flags);
  append_bytes(out, static_cast<std::uint16_t>(record));
  const bool legacy_count = file.minor < 4 || file.format <= 5;
  append_bytes(out, static_cast<std::uint32_t>(legacy_count ? file.points.size() : 0));
  append_zeros(out, 5 * 4);  // points by return
  for (double s : file.scale) append_bytes(out, s);
  for (double o : file.offset) append_bytes(out, o);
  append_zeros(out, 6 * 8);                   // bounds
  if (file.minor >= 3) append_zeros(out, 8);  // waveform data start
  if (file.minor >= 4) {
    append_zeros(out, 8 + 4);  // first EVLR, EVLR count
    append_bytes(out, static_cast<std::uint64_t>(file.points.size()));
    append_zeros(out, 15 * 8);
  }
  EXPECT_EQ(out.size(), size);
  return out;
}

void append_record(std::string& out, const LasFile& file, const LasPoint& p) {
  const std::size_t start = out.size();
  append_bytes(out, p.x);
  append_bytes(out, p.y);
  append_bytes(out, p.z);
  append_bytes(out, p.intensity);
  if (file.format <= 5) {
    // scan direction bit set, and the withheld flag above the 5-bit class
    out += static_cast<char>(p.return_number | (p.number_of_returns << 3) | 0x40);
    out += static_cast<char>(p.classification | 0x80);
  } else {
    out += static_cast<char>(p.return_number | (p.number_of_returns << 4));
    out += static_cast<char>(0xF3);  // classification flags, channel, direction, edge
    out += static_cast<char>(p.classification);
  }
  // Everything else (angles, GPS time, colours, waveforms, extra bytes) is filler the reader
  // must step over, so make it non-zero.
  out.append(start + kMinRecord[file.format] + file.extra_bytes - out.size(), '\xAB');
}

std::string las_bytes(const LasFile& file) {
  std::string vlr;
  if (file.with_vlr) append_vlr(vlr);
  std::string out = header_bytes(file, vlr.size()) + vlr;
  for (const LasPoint& p : file.points) append_record(out, file, p);
  return out;
}

std::vector<LasPoint> sample_points(bool wide_returns) {
  return {
      {0, 0, 0, 0, 1, 1, 2},
      {123456, -98765, 4321, 65535, 2, 3, 6},
      {2147483647, -2147483647 - 1, -1, 777, wide_returns ? 9 : 5, wide_returns ? 15 : 7,
       wide_returns ? 200 : 31},
  };
}

struct LasCase {
  int minor;
  int format;
};

class LasFormats : public ::testing::TestWithParam<LasCase> {};

TEST_P(LasFormats, ReadsScaledPositionsAndFields) {
  LasFile file;
  file.minor = GetParam().minor;
  file.format = GetParam().format;
  file.points = sample_points(file.format >= 6);
  TempDir dir;
  const auto path = dir / "points.las";
  write_text(path, las_bytes(file));
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), file.points.size());
  EXPECT_FALSE(cloud.has_normals());
  ASSERT_GE(cloud.scalars.size(), 4u);  // these four first, then the format's other fields
  EXPECT_EQ(cloud.scalars[0].name, "intensity");
  EXPECT_EQ(cloud.scalars[1].name, "return_number");
  EXPECT_EQ(cloud.scalars[2].name, "number_of_returns");
  EXPECT_EQ(cloud.scalars[3].name, "classification");
  for (std::size_t i = 0; i < file.points.size(); ++i) {
    const LasPoint& p = file.points[i];
    SCOPED_TRACE(i);
    EXPECT_DOUBLE_EQ(cloud.positions[i].x(), p.x * 0.01 + 550000.0);
    EXPECT_DOUBLE_EQ(cloud.positions[i].y(), p.y * 0.01 + 4200000.0);
    EXPECT_DOUBLE_EQ(cloud.positions[i].z(), p.z * 0.001 + 10.0);
    EXPECT_EQ(cloud.scalars[0].values[i], p.intensity);
    EXPECT_EQ(cloud.scalars[1].values[i], p.return_number);
    EXPECT_EQ(cloud.scalars[2].values[i], p.number_of_returns);
    EXPECT_EQ(cloud.scalars[3].values[i], p.classification);
  }
}

INSTANTIATE_TEST_SUITE_P(VersionsAndFormats, LasFormats,
                         ::testing::Values(LasCase{0, 0}, LasCase{1, 1}, LasCase{2, 3},
                                           LasCase{3, 1}, LasCase{4, 3}, LasCase{4, 6},
                                           LasCase{4, 7}, LasCase{4, 10}),
                         [](const auto& info) {
                           return "v1_" + std::to_string(info.param.minor) + "_format" +
                                  std::to_string(info.param.format);
                         });

TEST(LasReader, SkipsVlrsAndExtraBytes) {
  LasFile file;
  file.format = 1;
  file.with_vlr = true;
  file.extra_bytes = 13;
  file.scale = {0.5, 0.25, 2.0};
  file.offset = {-1.0, 0.0, 1e6};
  file.points = sample_points(false);
  TempDir dir;
  const auto path = dir / "extra.las";
  write_text(path, las_bytes(file));
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_EQ(cloud.positions[1],
            Eigen::Vector3d(123456 * 0.5 - 1.0, -98765 * 0.25, 4321 * 2.0 + 1e6));
  EXPECT_EQ(cloud.find_scalar("intensity")->values[2], 777);
}

TEST(LasReader, UppercaseExtension) {
  LasFile file;
  file.points = sample_points(false);
  TempDir dir;
  const auto path = dir / "POINTS.LAS";
  write_text(path, las_bytes(file));
  EXPECT_EQ(read_point_cloud(path).size(), 3u);
}

// ---------------------------------------------------------------- errors

void expect_las_error(const std::string& bytes, const std::string& phrase,
                      const std::string& name = "bad.las") {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, bytes);
  expect_read_error(path, phrase);
}

LasFile valid_file() {
  LasFile file;
  file.points = sample_points(false);
  return file;
}

TEST(LasReaderErrors, SignatureAndHeader) {
  std::string bytes = las_bytes(valid_file());
  expect_las_error("LASX" + bytes.substr(4), "not a LAS file (bad signature");
  expect_las_error("LAS", "bad signature");
  expect_las_error(bytes.substr(0, 200), "truncated LAS header");
  std::string version = bytes;
  version[24] = 2;
  expect_las_error(version, "unsupported LAS version 2.2");
  version[24] = 1;
  version[25] = 5;
  expect_las_error(version, "unsupported LAS version 1.5");
  std::string header_size = bytes;
  header_size[94] = 100;
  expect_las_error(header_size, "bad header size 100");
  std::string offset = bytes;
  offset[96] = 10;
  expect_las_error(offset, "bad offset to point data 10");
}

TEST(LasReaderErrors, FormatsAndRecords) {
  LasFile laz = valid_file();
  laz.format_flags = 0x80;
  expect_las_error(las_bytes(laz), "compressed LAZ is not supported");
  expect_las_error(las_bytes(laz), "compressed LAZ is not supported", "renamed.laz");
  std::string format = las_bytes(valid_file());
  format[104] = 11;
  expect_las_error(format, "unsupported point data format 11");
  std::string record = las_bytes(valid_file());
  record[105] = 20;  // format 3 needs 34
  expect_las_error(record, "record length 20 too short for point format 3 (needs 34)");
}

TEST(LasReaderErrors, CountsAndScale) {
  LasFile file = valid_file();
  const std::string bytes = las_bytes(file);
  expect_las_error(bytes.substr(0, bytes.size() - 1),
                   "truncated point data: header declares 3 points, file holds 2");
  file.points.clear();
  expect_las_error(las_bytes(file), "contains no points");
  LasFile scale = valid_file();
  scale.scale[1] = 0.0;
  expect_las_error(las_bytes(scale), "invalid y scale factor 0");
  LasFile offset = valid_file();
  offset.offset[2] = std::numeric_limits<double>::quiet_NaN();
  expect_las_error(las_bytes(offset), "invalid z offset");
  LasFile short14 = valid_file();
  short14.minor = 4;
  std::string bytes14 = las_bytes(short14);
  bytes14[94] = static_cast<char>(235);  // a 1.3-sized header in a 1.4 file
  bytes14[95] = 0;
  expect_las_error(bytes14, "LAS 1.4 header size 235 is below 375");
}

template <typename T>
void put(std::string& bytes, std::size_t at, T value) {
  std::memcpy(bytes.data() + at, &value, sizeof(T));
}

template <typename T>
T get(const std::string& bytes, std::size_t at) {
  T value;
  std::memcpy(&value, bytes.data() + at, sizeof(T));
  return value;
}

TEST(LasReader, WavePacketFieldsAreAttributes) {
  // Formats 4, 5, 9 and 10: each point's waveform descriptor, offset, size, return location and
  // x(t) y(t) z(t). They had been kept only in a LAS output's raw records, and a PLY output or
  // read() had dropped them.
  for (const auto [minor, format, at] :
       {std::array<int, 3>{3, 4, 28}, {3, 5, 34}, {4, 9, 30}, {4, 10, 38}}) {
    SCOPED_TRACE(format);
    LasFile file;
    file.minor = minor;
    file.format = format;
    file.points = sample_points(false);
    std::string bytes = las_bytes(file);
    const std::size_t records = header_size(minor);
    const std::size_t length = kMinRecord[format];
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t record = records + i * length + at;
      put<std::uint8_t>(bytes, record, static_cast<std::uint8_t>(1 + i));
      put<std::uint64_t>(bytes, record + 1, (std::uint64_t{1} << 40) + 60 * i);
      put<std::uint32_t>(bytes, record + 9, 240);
      put<float>(bytes, record + 13, 1250.5f);
      put<float>(bytes, record + 17, 0.25f);
      put<float>(bytes, record + 21, -0.5f);
      put<float>(bytes, record + 25, -1e-4f * static_cast<float>(i));
    }
    TempDir dir;
    write_text(dir / "wave.las", bytes);
    const PointCloud cloud = read_point_cloud(dir / "wave.las");
    const auto value = [&](const char* name, std::size_t i) {
      const ScalarField* field = cloud.find_scalar(name);
      EXPECT_NE(field, nullptr) << name;
      return field == nullptr ? std::nan("") : field->values[i];
    };
    EXPECT_EQ(value("wave_packet_index", 2), 3);
    EXPECT_EQ(value("waveform_data_offset", 2), std::ldexp(1.0, 40) + 120);
    EXPECT_EQ(value("waveform_packet_size", 1), 240);
    EXPECT_EQ(value("return_point_waveform_location", 0), 1250.5);
    EXPECT_EQ(value("waveform_xt", 1), 0.25);
    EXPECT_EQ(value("waveform_yt", 1), -0.5);
    EXPECT_EQ(value("waveform_zt", 2), -2e-4f);
    EXPECT_EQ(cloud.find_scalar("waveform_packet_size")->type, ScalarType::uint32);
    EXPECT_EQ(cloud.find_scalar("waveform_xt")->type, ScalarType::float32);
    EXPECT_EQ(cloud.find_scalar("waveform_data_offset")->type, ScalarType::float64);
  }
}

TEST(LasReaderErrors, AVlrThatRunsIntoThePointsIsDamage) {
  // The records were read from inside the VLRs, and the cut VLR (a CRS) dropped, silently.
  LasFile file = valid_file();
  file.with_vlr = true;
  std::string long_payload = las_bytes(file);
  put<std::uint16_t>(long_payload, 227 + 20, 200);
  expect_las_error(long_payload,
                   "VLR 1 of 1 (254 bytes at byte 227) runs past the offset to point data 291");
  std::string cut_header = las_bytes(file);  // the offset to point data inside the VLR's header
  put<std::uint32_t>(cut_header, 100, 2);
  put<std::uint32_t>(cut_header, 96, 227 + 64 + 30);
  expect_las_error(cut_header, "VLR 2 of 2 (54 bytes at byte 291) runs past the offset");
  // Fewer VLRs than the count, or padding after them (LAS 1.0 writers), are read; both too.
  std::string fewer = las_bytes(file);
  put<std::uint32_t>(fewer, 100, 5);
  TempDir dir;
  write_text(dir / "fewer.las", fewer);
  EXPECT_EQ(read_point_cloud(dir / "fewer.las").size(), 3u);
  std::string padded = las_bytes(file);
  padded.insert(227 + 64, "\xDD\xCC");
  put<std::uint32_t>(padded, 96, 227 + 64 + 2);
  put<std::uint32_t>(padded, 100, 2);
  write_text(dir / "padded.las", padded);
  EXPECT_EQ(read_point_cloud(dir / "padded.las").size(), 3u);
}

/// A LAS 1.4 (or 1.3) file of valid_file()'s points followed by `trailer`.
std::string las_with_trailer(int minor, const std::string& trailer) {
  LasFile file = valid_file();
  file.minor = minor;
  return las_bytes(file) + trailer;
}

TEST(LasReaderErrors, PointsThatRunIntoTheEvlrsOrWaveformsAreRefused) {
  // An EVLR's bytes were read as points, and the output's header then pointed to none.
  std::string evlr = las_with_trailer(4, std::string(60 + 8, 'E'));
  const std::size_t records_end = 375 + 3 * 34;
  put<std::uint64_t>(evlr, 235, records_end - 34);  // the first EVLR inside the last record
  put<std::uint32_t>(evlr, 243, 1);
  expect_las_error(evlr,
                   "the header declares 3 points, but the waveform data or EVLRs it points to "
                   "start at byte 443, after 2 points");
  // LAS 1.3 internal waveforms (global encoding bit 1).
  std::string waveform = las_with_trailer(3, std::string(60 + 8, 'W'));
  put<std::uint16_t>(waveform, 6, 2);
  put<std::uint64_t>(waveform, 227, 235 + 34);
  expect_las_error(waveform, "start at byte 269, after 1 points");
  // Without the bit, or with no EVLR counted, the offsets are not read: the points are.
  put<std::uint16_t>(waveform, 6, 0);
  put<std::uint32_t>(evlr, 243, 0);
  TempDir dir;
  write_text(dir / "waveform.las", waveform);
  write_text(dir / "evlr.las", evlr);
  EXPECT_EQ(read_point_cloud(dir / "waveform.las").size(), 3u);
  EXPECT_EQ(read_point_cloud(dir / "evlr.las").size(), 3u);
}

TEST(LasWriter, ALas13TrailerIsAnEvlrOnlyWhenTheHeaderPointsToItsWaveforms) {
  TempDir dir;
  const auto rewrite = [&](const std::string& input) {
    write_text(dir / "in.las", input);
    io::write_las(dir / "out.las", read_point_cloud(dir / "in.las"));
    return read_file(dir / "out.las");
  };
  // Bytes after the records that no header field points to: trailing data, no EVLR (the output
  // claimed one EVLR of zeros at the end of the records).
  const std::string junk = rewrite(las_with_trailer(3, std::string(100, '\0')));
  EXPECT_EQ(get<std::uint64_t>(junk, 235), 0u);
  EXPECT_EQ(get<std::uint32_t>(junk, 243), 0u);
  // Internal waveforms 9 bytes after the records: the one EVLR starts where they moved to.
  std::string waveform = las_with_trailer(3, "PADPADPAD" + std::string(60 + 8, 'W'));
  put<std::uint16_t>(waveform, 6, 2);
  put<std::uint64_t>(waveform, 227, 235 + 3 * 34 + 9);
  const std::string moved = rewrite(waveform);
  const std::uint64_t records_end =
      get<std::uint32_t>(moved, 96) + 3 * get<std::uint16_t>(moved, 105);
  EXPECT_EQ(get<std::uint64_t>(moved, 227), records_end + 9);
  EXPECT_EQ(get<std::uint64_t>(moved, 235), records_end + 9);
  EXPECT_EQ(get<std::uint32_t>(moved, 243), 1u);
  EXPECT_EQ(moved.substr(records_end), waveform.substr(235 + 3 * 34));
}

TEST(LasWriter, TrailerOffsetsPastTheInputsEndAreDropped) {
  // A first EVLR or waveform start beyond the input's last byte had been moved as any other,
  // so that the output pointed past its own end.
  TempDir dir;
  std::string input = las_with_trailer(4, std::string(60 + 8, 'E'));
  put<std::uint64_t>(input, 235, input.size() + 1000);
  put<std::uint32_t>(input, 243, 1);
  put<std::uint16_t>(input, 6, 2);  // internal waveforms, also past the end
  put<std::uint64_t>(input, 227, input.size());
  write_text(dir / "in.las", input);
  io::write_las(dir / "out.las", read_point_cloud(dir / "in.las"));
  const std::string output = read_file(dir / "out.las");
  EXPECT_EQ(get<std::uint64_t>(output, 227), 0u);
  EXPECT_EQ(get<std::uint64_t>(output, 235), 0u);
  EXPECT_EQ(get<std::uint32_t>(output, 243), 0u);
  // The trailing bytes are still kept, as trailing data.
  EXPECT_EQ(output.substr(output.size() - 68), std::string(68, 'E'));
}

/// An Extra Bytes VLR (LASF_Spec 4) of descriptors of `type` named `names`.
std::string extra_bytes_vlr(std::uint8_t type, const std::vector<std::string>& names) {
  std::string out;
  append_bytes(out, std::uint16_t{0});
  out += std::string("LASF_Spec") + std::string(7, '\0');
  append_bytes(out, std::uint16_t{4});
  append_bytes(out, static_cast<std::uint16_t>(192 * names.size()));
  append_zeros(out, 32);
  for (const std::string& name : names) {
    std::string descriptor(192, '\0');
    descriptor[2] = static_cast<char>(type);
    descriptor.replace(4, name.size(), name);
    out += descriptor;
  }
  return out;
}

TEST(LasWriter, OfTwoExtraBytesVlrsTheFirstDescribesTheRecordsInAndOut) {
  // The reader took the first, the writer the last: the output described the same bytes twice.
  LasFile file = valid_file();
  file.extra_bytes = 8;
  std::string bytes = las_bytes(file);
  const std::string vlrs =
      extra_bytes_vlr(9, {"first_a", "first_b"}) + extra_bytes_vlr(10, {"second"});
  bytes.insert(227, vlrs);
  put<std::uint32_t>(bytes, 96, static_cast<std::uint32_t>(227 + vlrs.size()));
  put<std::uint32_t>(bytes, 100, 2);
  TempDir dir;
  write_text(dir / "in.las", bytes);
  PointCloud cloud = read_point_cloud(dir / "in.las");
  EXPECT_NE(cloud.find_scalar("first_b"), nullptr);
  EXPECT_EQ(cloud.find_scalar("second"), nullptr);
  cloud.scalars.push_back({"sigma", std::vector<double>(3, 0.5), ScalarType::float32, "s"});
  io::write_las(dir / "out.las", cloud);
  const std::string out = read_file(dir / "out.las");
  std::vector<std::string> names;
  std::size_t vlr = get<std::uint16_t>(out, 94);
  for (std::uint32_t i = 0; i < get<std::uint32_t>(out, 100); ++i) {
    const auto payload = get<std::uint16_t>(out, vlr + 20);
    if (out.substr(vlr + 2, 9) == "LASF_Spec" && get<std::uint16_t>(out, vlr + 18) == 4) {
      for (std::size_t d = vlr + 54; d < vlr + 54 + payload; d += 192) {
        names.push_back(out.substr(d + 4, 32).c_str());
      }
    }
    vlr += 54 + payload;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"first_a", "first_b", "sigma"}));
  EXPECT_EQ(get<std::uint16_t>(out, 105), get<std::uint16_t>(bytes, 105) + 4);  // sigma alone
}

// ---------------------------------------------------------------- real data

TEST(LasRealData, ReadsUrbanLidar) {
  const auto path = shared_file("points/urban.las");
  if (path.empty()) GTEST_SKIP() << "../shared/data/points/urban.las is absent";
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 13511u);
  // The header's bounding box (max x, min x, max y, min y, max z, min z at byte 179).
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  double bounds[6];
  std::memcpy(bounds, bytes.data() + 179, sizeof bounds);
  Eigen::Vector3d low = cloud.positions[0], high = cloud.positions[0];
  for (const Eigen::Vector3d& p : cloud.positions) {
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  EXPECT_NEAR(high.x(), bounds[0], 1e-6);
  EXPECT_NEAR(low.x(), bounds[1], 1e-6);
  EXPECT_NEAR(high.y(), bounds[2], 1e-6);
  EXPECT_NEAR(low.y(), bounds[3], 1e-6);
  EXPECT_NEAR(high.z(), bounds[4], 1e-6);
  EXPECT_NEAR(low.z(), bounds[5], 1e-6);
  EXPECT_GT(low.x(), 5.0e5);
  EXPECT_LT(high.x(), 6.0e5);
  EXPECT_GT(low.y(), 4.1e6);
  EXPECT_LT(high.y(), 4.3e6);
  const ScalarField* intensity = cloud.find_scalar("intensity");
  ASSERT_NE(intensity, nullptr);
  EXPECT_GT(*std::max_element(intensity->values.begin(), intensity->values.end()), 0.0);
  const ScalarField* returns = cloud.find_scalar("return_number");
  ASSERT_NE(returns, nullptr);
  EXPECT_GE(*std::min_element(returns->values.begin(), returns->values.end()), 1.0);
}

}  // namespace
}  // namespace vbnoise::test
