// Writes the seed corpora of the fuzz harnesses: small valid files of every variant each reader
// accepts, one folder per harness. scripts/fuzz.sh runs it before fuzzing:
//   vbnoise_fuzz_seeds OUT_DIR     writes OUT_DIR/<harness>/<seed>
#include <lzf.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "vbnoise/io/point_io.hpp"

namespace {

namespace fs = std::filesystem;

void write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <typename T>
void append(std::string& out, T value, bool big_endian = false) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big_endian) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
  }
  out.append(raw, sizeof(T));
}

/// A small wavy patch: 5 x 5 points, the same for every format.
std::vector<Eigen::Vector3d> patch() {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) points.emplace_back(i * 0.5, j * 0.5, 0.1 * std::sin(i + 2.0 * j));
  }
  return points;
}

std::string xyz_lines(bool with_normals, const char* separator) {
  std::string text;
  for (const Eigen::Vector3d& p : patch()) {
    text += std::to_string(p.x()) + separator + std::to_string(p.y()) + separator +
            std::to_string(p.z());
    if (with_normals) text += std::string(separator) + "0" + separator + "0" + separator + "1";
    text += "\n";
  }
  return text;
}

void ply_seeds(const fs::path& dir) {
  std::string ascii =
      "ply\nformat ascii 1.0\ncomment seed\nelement vertex 25\nproperty float x\n"
      "property float y\nproperty double z\nproperty float nx\nproperty float ny\n"
      "property float nz\nproperty uchar quality\nelement face 2\n"
      "property list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3d& p : patch()) {
    ascii += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) +
             " 0 0 1 7\n";
  }
  write(dir / "ascii.ply", ascii + "3 0 1 5\n4 1 2 7 6\n");
  vbnoise::PointCloud cloud;
  cloud.positions = patch();
  cloud.normals.assign(cloud.size(), Eigen::Vector3d(0, 0, 1));
  cloud.scalars.push_back({"scalar_sigma", std::vector<double>(cloud.size(), 0.25)});
  vbnoise::io::write_ply(dir / "binary_little_endian.ply", cloud);
  std::string big =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar uint "
      "vertex_index\nelement vertex 25\nproperty short x\nproperty int y\nproperty float z\n"
      "end_header\n";
  big += '\3';
  for (std::uint32_t index : {0u, 1u, 5u}) append(big, index, true);
  for (const Eigen::Vector3d& p : patch()) {
    append(big, static_cast<std::int16_t>(2 * p.x()), true);
    append(big, static_cast<std::int32_t>(2 * p.y()), true);
    append(big, static_cast<float>(p.z()), true);
  }
  write(dir / "binary_big_endian.ply", big);
}

void text_seeds(const fs::path& dir) {
  write(dir / "points.xyz", "# x y z\n" + xyz_lines(false, " "));
  write(dir / "normals.csv", "x,y,z,nx,ny,nz\n// comment\n" + xyz_lines(true, ","));
  write(dir / "tabs_crlf.txt", "1\t2\t3\r\n4\t5\t6\r\n7 8 9.5e-3\r\n");
  write(dir / "decimal_commas.csv", "X;Y;Z\r\n1,5;2;-3,25\r\n4;5,125;6\r\n");
  write(dir / "decimal_commas_tabs.txt", "1,5\t2,25\t3\n4\t5\t6,5\n");
  write(dir / "scans.pts", "2\n1 2 3 10 255 0 0\n4 5 6 11 0 255 0\n1\n7 8 9 12 0 0 255\n");
  write(dir / "named.csv", "//X,Y,Z,R,G,B,Intensity\n1,2,3,255,0,0,0.5\n4,5,6,0,255,0,1\n");
  write(dir / "excel.csv", "sep=;\r\nx;y;z\r\n1,5;2;3\r\n4;5;6,5\r\n");
  write(dir / "rgb.txt", "1 2 3 255 128 0\n4 5 6 0 0 1\n");
  // The harness reads the first line as given column names too (ReadOptions::columns).
  write(dir / "given_columns.txt", "x y z intensity\n1 2 3 40\n4 5 6 70\n");
  write(dir / "given_named.csv", "Gps Time,z,nx,ny,nz,y,x\n1,2,0,0,1,3,4\n");
}

void off_seeds(const fs::path& dir) {
  std::string off = "OFF\n25 2 0\n" + xyz_lines(false, " ") + "3 0 1 5\n4 1 2 7 6\n";
  write(dir / "mesh.off", off);
  write(dir / "normals.off", "NOFF 25 1 0\n" + xyz_lines(true, " ") + "3 0 1 5\n");
  write(dir / "colours.off",
        "STCOFF\n# comment\n3 1\n0 0 0 1 0 0 1 0.5 0.5\n1 0 0 0 1 0 1 0 0\n"
        "0 1 0 0 0 1 1 1 1\n3 0 1 2 255 0 0\n");
}

/// A LAS file of the patch, version 1.`minor`, point format `format`.
std::string las_file(int minor, int format, bool with_vlr) {
  constexpr std::size_t kRecord[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  const std::size_t header = minor <= 2 ? 227 : minor == 3 ? 235 : 375;
  const std::size_t vlr = with_vlr ? 54 + 4 : 0;
  const std::vector<Eigen::Vector3d> points = patch();
  std::string out = "LASF" + std::string(20, '\0');
  out += static_cast<char>(1);
  out += static_cast<char>(minor);
  out += std::string(64, 'S');
  append(out, std::uint16_t{1});
  append(out, std::uint16_t{2024});
  append(out, static_cast<std::uint16_t>(header));
  append(out, static_cast<std::uint32_t>(header + vlr));
  append(out, std::uint32_t{with_vlr ? 1u : 0u});
  out += static_cast<char>(format);
  append(out, static_cast<std::uint16_t>(kRecord[format]));
  append(out, static_cast<std::uint32_t>(format <= 5 ? points.size() : 0));
  out.append(20, '\0');
  for (double scale : {0.01, 0.01, 0.001}) append(out, scale);
  for (double offset : {100.0, 200.0, 0.0}) append(out, offset);
  out.append(48 + (minor >= 3 ? 8 : 0), '\0');
  if (minor >= 4) {
    out.append(12, '\0');
    append(out, static_cast<std::uint64_t>(points.size()));
    out.append(120, '\0');
  }
  if (with_vlr) out += std::string(2, '\0') + std::string(16, 'U') + std::string(36, '\0') + "VLR!";
  for (const Eigen::Vector3d& p : points) {
    const std::size_t start = out.size();
    append(out, static_cast<std::int32_t>(p.x() * 100));
    append(out, static_cast<std::int32_t>(p.y() * 100));
    append(out, static_cast<std::int32_t>(p.z() * 1000));
    append(out, std::uint16_t{300});
    out += static_cast<char>(format <= 5 ? 0x09 : 0x11);
    out += static_cast<char>(2);
    out.append(start + kRecord[format] - out.size(), '\x01');
  }
  return out;
}

void las_seeds(const fs::path& dir) {
  write(dir / "v12_format0.las", las_file(2, 0, false));
  write(dir / "v12_format3_vlr.las", las_file(2, 3, true));
  write(dir / "v13_format1.las", las_file(3, 1, false));
  write(dir / "v14_format6.las", las_file(4, 6, true));
  write(dir / "v14_format10.las", las_file(4, 10, false));
}

std::string pcd_header(const char* data, std::size_t points) {
  const std::string n = std::to_string(points);
  return "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z _ intensity\n"
         "SIZE 4 4 8 4 4 4 1 2\nTYPE F F F F F F U U\nCOUNT 1 1 1 1 1 1 2 1\nWIDTH " +
         n + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + n + "\nDATA " + data + "\n";
}

/// The compressed columns of the PCD seeds (no bytes for `_`), as LZF with its size prefix.
std::string compressed_body(const std::vector<Eigen::Vector3d>& points) {
  std::string raw;
  for (int axis = 0; axis < 2; ++axis) {
    for (const Eigen::Vector3d& p : points) append(raw, static_cast<float>(p[axis]));
  }
  for (const Eigen::Vector3d& p : points) append(raw, p.z());
  for (float normal : {0.0f, 0.0f, 1.0f}) {
    for (std::size_t i = 0; i < points.size(); ++i) append(raw, normal);
  }
  for (std::size_t i = 0; i < points.size(); ++i) append(raw, static_cast<std::uint16_t>(i));
  std::string packed(raw.size() + raw.size() / 16 + 64, '\0');
  const unsigned size = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                     static_cast<unsigned>(packed.size()));
  std::string body;
  append(body, static_cast<std::uint32_t>(size));
  append(body, static_cast<std::uint32_t>(raw.size()));
  return body + packed.substr(0, size);
}

void pcd_seeds(const fs::path& dir, const fs::path& lzf_dir) {
  const std::vector<Eigen::Vector3d> points = patch();
  std::string ascii = pcd_header("ascii", points.size());
  std::string binary = pcd_header("binary", points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    ascii += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) +
             " 0 0 1 9 9 " + std::to_string(i) + "\n";
    append(binary, static_cast<float>(p.x()));
    append(binary, static_cast<float>(p.y()));
    append(binary, p.z());
    for (float normal : {0.0f, 0.0f, 1.0f}) append(binary, normal);
    binary += "\x09\x09";
    append(binary, static_cast<std::uint16_t>(i));
  }
  write(dir / "ascii.pcd", ascii);
  write(dir / "binary.pcd", binary);
  const std::string compressed = compressed_body(points);
  write(dir / "binary_compressed.pcd", pcd_header("binary_compressed", points.size()) + compressed);
  write(dir / "v05.pcd", "COLUMNS x y z\nPOINTS 3\nDATA ascii\n0 0 0\n1 0 0\n0 1 0\n");
  // fuzz_pcd_lzf: layout byte, points - 1, then the stream alone (the harness adds the rest).
  for (int layout = 0; layout < 2; ++layout) {
    std::string raw;
    for (int axis = 0; axis < 3; ++axis) {
      for (const Eigen::Vector3d& p : points) {
        if (layout == 0) append(raw, static_cast<float>(p[axis]));
        if (layout == 1) raw += static_cast<char>(10 * p[axis]);
      }
    }
    std::string packed(raw.size() + 64, '\0');
    const unsigned size = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), packed.data(),
                                       static_cast<unsigned>(packed.size()));
    std::string seed;
    seed += static_cast<char>(layout);
    seed += static_cast<char>(points.size() - 1);
    write(lzf_dir / ("layout" + std::to_string(layout)), seed + packed.substr(0, size));
  }
}

void conf_seeds(const fs::path& dir) {
  write(dir / "two_scans.conf",
        "camera 0 0 0 0 0 0 1\n# comment\nbmesh a.xyz 0 0 0 0 0 0 1\n"
        "bmesh b.ply 0.1 -0.2 0.3 0 0.7071 0 0.7071\n");
  write(dir / "one_scan.conf", "bmesh b.ply 1e-3 2 3 0.5 0.5 0.5 0.5\r\n");
}

void estimate_seeds(const fs::path& dir) {
  // int8: a bumpy 20 x 20 grid; float32: a noisy sphere; float64: two far clusters.
  std::string grid = {0, 0};
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      grid += static_cast<char>(i * 5 - 50);
      grid += static_cast<char>(j * 5 - 50);
      grid += static_cast<char>((i * 7 + j * 13) % 5);
    }
  }
  write(dir / "grid_int8", grid);
  std::string sphere = {1, 2};
  std::uint32_t state = 1;
  for (int i = 0; i < 600; ++i) {
    state = state * 1664525u + 1013904223u;
    const double u = (state >> 8) / 16777216.0 * 2 - 1, t = i * 2.39996;
    const double s = std::sqrt(1 - u * u) * (1 + 0.01 * ((state >> 4) % 7));
    for (double v : {s * std::cos(t), s * std::sin(t), u}) append(sphere, static_cast<float>(v));
  }
  write(dir / "sphere_float32", sphere);
  std::string clusters = {2, 4};
  for (int i = 0; i < 120; ++i) {
    const double far = i % 2 ? 1e6 : 0.0;
    for (double v : {far + (i % 11), far + (i % 7) * 1.3, 0.01 * (i % 3)}) append(clusters, v);
  }
  write(dir / "two_clusters_float64", clusters);
}

/// The stream harness's seeds: the binary PLY and the LAS seeds, behind the byte that picks
/// the extension (even: .ply, odd: .las).
void stream_seeds(const fs::path& ply, const fs::path& las, const fs::path& dir) {
  fs::create_directories(dir);
  for (const auto& [from, prefix] : {std::pair{ply, '\0'}, std::pair{las, '\1'}}) {
    for (const auto& entry : fs::directory_iterator(from)) {
      std::ifstream in(entry.path(), std::ios::binary);
      std::stringstream bytes;
      bytes << in.rdbuf();
      write(dir / entry.path().filename(), std::string(1, prefix) + bytes.str());
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: vbnoise_fuzz_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  ply_seeds(out / "fuzz_ply");
  text_seeds(out / "fuzz_text");
  off_seeds(out / "fuzz_off");
  las_seeds(out / "fuzz_las");
  pcd_seeds(out / "fuzz_pcd", out / "fuzz_pcd_lzf");
  conf_seeds(out / "fuzz_conf");
  estimate_seeds(out / "fuzz_estimate");
  stream_seeds(out / "fuzz_ply", out / "fuzz_las", out / "fuzz_point_stream");
  return 0;
}
