// Text point sets: separators, comments, CSV headers, column rules, errors with line numbers,
// and the kitten / cube files when present.
#include <cmath>

#include "io_test_util.hpp"

namespace vbnoise::test {
namespace {

using io::read_point_cloud;

PointCloud read_text(const std::string& name, const std::string& content) {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, content);
  return read_point_cloud(path);
}

void expect_text_error(const std::string& name, const std::string& content,
                       const std::string& phrase) {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, content);
  expect_read_error(path, phrase);
}

TEST(TextReader, ReadsPositionsExactly) {
  const PointCloud cloud = read_text("points.xyz", "0.1 0.2 0.3\n-1e-300 1e300 -0\n4 5 6");
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_FALSE(cloud.has_normals());
  EXPECT_TRUE(cloud.scalars.empty());
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(-1e-300, 1e300, 0));
  EXPECT_TRUE(std::signbit(cloud.positions[1].z()));
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3d(4, 5, 6));  // no final newline
  // Below the smallest double, 0 as strtod reads it (it was "non-number '1e-400'"); 1e999
  // stays an error (BadNumbers).
  const PointCloud tiny =
      read_text("tiny.xyz", "1e-400 -2.5e-999 3\n0." + std::string(400, '0') + "1 0 0\n");
  EXPECT_EQ(tiny.positions[0], Eigen::Vector3d(0, 0, 3));
  EXPECT_TRUE(std::signbit(tiny.positions[0].y()));
  EXPECT_EQ(tiny.positions[1], Eigen::Vector3d(0, 0, 0));
}

TEST(TextReader, ReadsNormals) {
  const PointCloud cloud = read_text("normals.pwn", "1 2 3 0 0 1\n4 5 6 0.6 -0.8 0\n");
  ASSERT_EQ(cloud.size(), 2u);
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(cloud.normals[0], Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(cloud.normals[1], Eigen::Vector3d(0.6, -0.8, 0));
  EXPECT_TRUE(cloud.double_normals);  // decimals, kept as parsed: the writers keep them double
}

TEST(TextReader, AcceptsCommasTabsCommentsAndCrlf) {
  const PointCloud cloud = read_text("mixed.csv",
                                     "# exported points\r\n"
                                     "   // another comment\r\n"
                                     "\r\n"
                                     "1,2,3\r\n"
                                     "  4, 5 ,\t6\r\n"
                                     "\t# indented comment\n"
                                     "+7.5e0\t8e-1   -9.25\n"
                                     "\n");
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3d(7.5, 0.8, -9.25));
}

TEST(TextReader, ReadsSemicolonsAndDecimalCommas) {
  // A spreadsheet's CSV in much of Europe: ';' between values, ',' the decimal point. It was
  // "non-number '1,5;2;3,25'".
  const PointCloud excel = read_text("excel.csv", "X;Y;Z\r\n1,5;2;-3,25\r\n4;5,125;6\r\n");
  ASSERT_EQ(excel.size(), 2u);
  EXPECT_EQ(excel.positions[0], Eigen::Vector3d(1.5, 2, -3.25));
  EXPECT_EQ(excel.positions[1], Eigen::Vector3d(4, 5.125, 6));
  // CloudCompare's semicolon export keeps the decimal point.
  EXPECT_EQ(read_text("cc.txt", "//X;Y;Z;R;G;B\n1.5;2;3;255;0;0\n").positions[0],
            Eigen::Vector3d(1.5, 2, 3));
  // Tabs and decimal commas were read as six values: 1 5 2 25 3 0 became x y z and normals.
  const PointCloud tabs = read_text("tabs.txt", "1,5\t2,25\t3\n4\t5\t6,5\n");
  ASSERT_EQ(tabs.size(), 2u);
  EXPECT_FALSE(tabs.has_normals());
  EXPECT_EQ(tabs.positions[0], Eigen::Vector3d(1.5, 2.25, 3));
  EXPECT_EQ(tabs.positions[1], Eigen::Vector3d(4, 5, 6.5));
  // Commas that cannot be decimal points still separate.
  EXPECT_EQ(read_text("ints.csv", "1,2,3\n").positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(read_text("spaced.csv", "1, 2, 3\n").positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(read_text("dots.csv", "1.5, 2,3\n").positions[0], Eigen::Vector3d(1.5, 2, 3));
  // The first line with a comma decides for the file; a later line that disagrees is an error.
  expect_text_error("mixed.txt", "1,5 2 3\n1,2,3\n", "line 2: expected 3 values as on line 1");
  expect_text_error("twice.txt", "1,5;2;3\n1,5,5;2;3\n", "line 2: non-number '1,5,5'");
  // A column-count error says how the file reads its commas.
  expect_text_error("note.txt", "1.5,2,3\n1,5 2 3\n",
                    "line 2: expected 3 values as on line 1, found 4 (commas separate values in "
                    "this file, as line 1 decided)");
  // A '.' and a decimal-looking comma in one value: thousands grouping, or a point and a
  // separator? It was read as a point and a normal, 1.234 56 987 65 12 34.
  expect_text_error("grouped.txt", "1.234,56\t987,65\t12,34\n",
                    "line 1: cannot tell decimal commas from separators in '1.234,56'");
  // With ';' only ';' separates: a French grouping blank is no separator.
  expect_text_error("french.pts", "1\n1 234,5;2;3\n", "line 2: non-number '1 234,5'");
}

TEST(TextReader, AnErrorShowsControlAndNonAsciiBytesEscaped) {
  // They had all printed as '?': a NUL, a tab inside a semicolon-separated value, a UTF-8 letter.
  expect_text_error("nul.xyz", std::string("1 2 3\n4 5 6\0\n", 13), "line 2: non-number '6\\x00'");
  expect_text_error("tab.csv", "1;2;3\n4;5\t7;6\n", "line 2: non-number '5\\t7'");
  expect_text_error("utf8.xyz", "1 2 3\n4 5 h\xc3\xb6\n", "line 2: non-number 'h\\xc3\\xb6'");
  expect_text_error("slash.xyz", "1 2 3\n4 5 a\\n\n", "line 2: non-number 'a\\\\n'");
}

TEST(TextReader, ACommentThatNamesTooManyColumnsIsPointedOut) {
  // numpy's "# x y z Reflectance (dB)" over blank-separated values reads as five names for four
  // values: no header. The error had only suggested a header, which the file seemed to have.
  expect_text_error("numpy.xyz", "# x y z Reflectance (dB)\n1 2 3 4\n5 6 7 8\n",
                    "found 4; the comment on line 1 reads as 5 names for these 4 values, so it "
                    "was no header: name the columns with --columns, one name per value");
  expect_text_error("upper.xyz", "# X Y Z Reflectance (dB)\n1 2 3 4\n5 6 7 8\n",
                    "the comment on line 1 reads as 5 names for these 4 values");
  // A comment that names no position is not taken for a header that failed.
  TempDir dir;
  write_text(dir / "note.xyz", "# exported by me\n1 2 3 4\n5 6 7 8\n");
  try {
    read_point_cloud(dir / "note.xyz");
    ADD_FAILURE() << "expected an IoError";
  } catch (const io::IoError& error) {
    EXPECT_EQ(std::string(error.what()).find("the comment on line"), std::string::npos);
  }
}

TEST(TextReader, AHeaderIsSplitAsTheDataIs) {
  // CloudCompare keeps blanks in field names: "Gps Time" is one column of six. Split at blanks
  // too, the header had seven names and was dropped, and the last three values became normals.
  const PointCloud cc = read_text("cc.txt",
                                  "//X;Y;Z;Intensity;Gps Time;Classification\n"
                                  "1.50000000;2.00000000;3.00000000;100.000000;12345.500000;2\n");
  ASSERT_EQ(cc.size(), 1u);
  EXPECT_FALSE(cc.has_normals());
  EXPECT_EQ(cc.positions[0], Eigen::Vector3d(1.5, 2, 3));
  ASSERT_NE(cc.find_scalar("gps_time"), nullptr);  // a PLY property name holds no blank
  EXPECT_EQ(cc.find_scalar("gps_time")->values[0], 12345.5);
  EXPECT_EQ(cc.find_scalar("classification")->values[0], 2.0);
  const PointCloud tabs = read_text("tabs.txt", "//X\tY\tZ\tScalar field\n1.5\t2\t3\t0.25\n");
  ASSERT_NE(tabs.find_scalar("scalar_field"), nullptr);
  EXPECT_EQ(tabs.find_scalar("scalar_field")->values[0], 0.25);
  // A header line never decides the separators: its ';' is a name's here.
  const PointCloud named = read_text("named.csv", "x,y,z,dist;m\n1.5,2,3,4\n");
  ASSERT_NE(named.find_scalar("dist;m"), nullptr);
  EXPECT_EQ(named.positions[0], Eigen::Vector3d(1.5, 2, 3));
  // A comma header over semicolon data still maps the columns.
  EXPECT_EQ(read_text("mixed.csv", "z,y,x\n1,5;2;3\n").positions[0], Eigen::Vector3d(3, 2, 1.5));
}

TEST(TextReader, AnUnnamedColumnIsAColumn) {
  // pandas' to_csv names no index column: ",x,y,z" over "0,1.5,2,3". The empty name had been
  // dropped, and the header's three names refused the four values.
  const PointCloud pandas = read_text("pandas.csv", ",x,y,z\n0,1.5,2,3\n1,4,5,6\n");
  ASSERT_EQ(pandas.size(), 2u);
  EXPECT_EQ(pandas.positions[1], Eigen::Vector3d(4, 5, 6));
  ASSERT_NE(pandas.find_scalar("unnamed_0"), nullptr);
  EXPECT_EQ(pandas.find_scalar("unnamed_0")->values[1], 1.0);
  const PointCloud middle = read_text("middle.txt", "x\ty\t\tz\n1\t2\t7\t3\n");
  EXPECT_EQ(middle.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(middle.find_scalar("unnamed_2")->values[0], 7.0);
  // A trailing separator on every line adds no column.
  const PointCloud trailing = read_text("trailing.csv", "x,y,z,\n1,2,3,\n");
  EXPECT_EQ(trailing.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(trailing.scalars.empty());
}

TEST(TextReader, GroupingIsRefusedAndPaddedCsvRead) {
  // Excel's tab-delimited save of grouped UTM coordinates: cut at the grouping commas, each line
  // was six values, a point and a normal.
  expect_text_error("utm.txt", "512,345\t5,123,456\t123\n",
                    "line 1: cannot tell decimal commas from separators in '512,345'");
  // A fixed-width CSV pads its values with blanks: its commas separate (it was refused).
  EXPECT_EQ(read_text("padded.csv", "   1.500,12345.678,   3.500\n").positions[0],
            Eigen::Vector3d(1.5, 12345.678, 3.5));
  EXPECT_EQ(read_text("spaced.csv", "1.500, 2.500,3.500\n").positions[0],
            Eigen::Vector3d(1.5, 2.5, 3.5));
}

TEST(TextReader, HeadersAsToolsWriteThem) {
  // numpy.savetxt(header=...) writes "# x y z r g b": the colours were read as normals.
  const PointCloud numpy = read_text("numpy.txt", "# x y z r g b\n1.5 2.5 3.5 255 0 10\n");
  EXPECT_FALSE(numpy.has_normals());
  EXPECT_EQ(numpy.find_scalar("blue")->values, (std::vector<double>{10}));
  // A name holding a number ("Band 1"), and a prose comment after the header.
  const PointCloud bands = read_text("bands.txt",
                                     "//X,Y,Z,Band 1,Band 2,Band 3\n# exported by a tool\n"
                                     "1.5,2.5,3.5,10,20,30\n");
  ASSERT_NE(bands.find_scalar("band_2"), nullptr);
  EXPECT_EQ(bands.find_scalar("band_2")->values, (std::vector<double>{20}));
  // A count line before the header comment (CloudCompare's point count option).
  EXPECT_NE(read_text("counted.txt", "1\n//X,Y,Z,R,G,B\n1,2,3,255,0,0\n").find_scalar("red"),
            nullptr);
  // Positions named otherwise: the first three columns, when the header names colours or
  // normals and every column (they were x y z nx ny nz by position: colours as normals).
  const PointCloud utm = read_text("utm.csv", "Easting,Northing,Elevation,R,G,B\n1,2,3,4,5,6\n");
  EXPECT_EQ(utm.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(utm.has_normals());
  EXPECT_EQ(utm.find_scalar("green")->values, (std::vector<double>{5}));
  const PointCloud units = read_text("units.csv", "X (m),Y (m),Z (m),Nx,Ny,Nz\n1,2,3,0,0,1\n");
  ASSERT_TRUE(units.has_normals());
  EXPECT_EQ(units.normals[0], Eigen::Vector3d(0, 0, 1));
  // PDAL's and PCL's names of the normals.
  EXPECT_TRUE(read_text("pdal.csv",
                        "\"X\",\"Y\",\"Z\",\"NormalX\",\"NormalY\",\"NormalZ\"\n"
                        "1,2,3,0,1,0\n")
                  .has_normals());
  EXPECT_TRUE(
      read_text("pcl.txt", "x y z normal_x normal_y normal_z\n1 2 3 0 1 0\n").has_normals());
  // A header one name short is a count error: it was split again at its blanks, and the names
  // shifted ("gps" and "time" for two columns).
  expect_text_error("short.csv", "x,y,z,Gps Time\n1,2,3,4,5\n",
                    "line 2: expected 4 values as on line 1, found 5");
  // A header of other names still leaves the columns by position.
  EXPECT_TRUE(read_text("abc.csv", "a,b,c,d,e,f\n1,2,3,0,0,1\n").has_normals());
}

/// read_point_cloud with ReadOptions::columns.
PointCloud read_named(const std::string& name, const std::string& content,
                      const std::string& columns) {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, content);
  return read_point_cloud(path, io::ReadOptions{columns});
}

void expect_named_error(const std::string& name, const std::string& content,
                        const std::string& columns, const std::string& phrase) {
  TempDir dir;
  const auto path = dir / name;
  write_text(path, content);
  SCOPED_TRACE(name + " with " + columns);
  expect_io_message(io_error_of([&] { read_point_cloud(path, io::ReadOptions{columns}); }), path,
                    phrase);
}

TEST(TextReader, GivenColumnsNameAHeaderlessFile) {
  // x y z intensity and CloudCompare's x y z r g b nx ny nz: their counts alone are refused.
  const std::string four = "1 2 3 40\n4 5 6 70\n";
  expect_text_error("four.xyz", four, "found 4");
  const PointCloud intensity = read_named("four.xyz", four, "x y z intensity");
  ASSERT_EQ(intensity.size(), 2u);
  EXPECT_EQ(intensity.positions[1], Eigen::Vector3d(4, 5, 6));
  ASSERT_NE(intensity.find_scalar("intensity"), nullptr);
  EXPECT_EQ(intensity.find_scalar("intensity")->values, (std::vector<double>{40, 70}));
  const PointCloud nine = read_named("cc.txt", "1 2 3 255 0 9 0 0 1\n", "x y z r g b nx ny nz");
  EXPECT_EQ(nine.normals.at(0), Eigen::Vector3d(0, 0, 1));
  ASSERT_NE(nine.find_scalar("red"), nullptr);
  EXPECT_EQ(nine.find_scalar("red")->type, ScalarType::uint8);
  EXPECT_EQ(nine.find_scalar("blue")->values, std::vector<double>{9});
  // In any order; names as a header's (lower case, blanks '_'); commas keep blanks in a name.
  const PointCloud moved = read_named("csv.csv", "40,1,2,3\n", "Gps Time, z, y, x");
  EXPECT_EQ(moved.positions.at(0), Eigen::Vector3d(3, 2, 1));
  ASSERT_NE(moved.find_scalar("gps_time"), nullptr);
  EXPECT_EQ(moved.find_scalar("gps_time")->values, std::vector<double>{40});
  // Semicolons and decimal commas in the data: the names split on their own.
  EXPECT_EQ(read_named("eu.csv", "1,5;2;3;4\n", "x y z i").positions.at(0),
            Eigen::Vector3d(1.5, 2, 3));
}

TEST(TextReader, GivenColumnsReplaceTheFilesOwn) {
  // The file's header line is skipped; a comment is not taken as the header.
  const PointCloud csv = read_named("h.csv", "a,b,c,d\n1,2,3,4\n", "d x y z");
  EXPECT_EQ(csv.positions.at(0), Eigen::Vector3d(2, 3, 4));
  const PointCloud cc = read_named("cc.txt", "//X,Y,Z,R,G,B\n1,2,3,255,0,0\n", "x y z a b c");
  EXPECT_FALSE(cc.has_normals());
  EXPECT_EQ(cc.find_scalar("red"), nullptr);
  EXPECT_NE(cc.find_scalar("c"), nullptr);
  // An extension that fixes its columns (.xyzn), a .pts with its count line.
  const PointCloud xyzn = read_named("o.xyzn", "1 2 3 4 5 6\n", "x y z u v w");
  EXPECT_FALSE(xyzn.has_normals());
  EXPECT_EQ(xyzn.find_scalar("w")->values, std::vector<double>{6});
  const PointCloud pts = read_named("s.pts", "2\n1 2 3 4 5\n6 7 8 9 10\n", "x y z i t");
  EXPECT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts.find_scalar("t")->values, (std::vector<double>{5, 10}));
  // An empty string reads as no columns given; a line end is a blank (names from readline()).
  EXPECT_TRUE(read_named("n.xyz", "1 2 3 0 0 1\n", "").has_normals());
  EXPECT_NE(read_named("nl.xyz", "1 2 3 4\n", "x y z i\n").find_scalar("i"), nullptr);
  EXPECT_NE(read_named("nl.csv", "1,2,3,4\n", "x,y,z,i\r\n").find_scalar("i"), nullptr);
}

TEST(TextReaderErrors, GivenColumnsMustNameEveryValueAndThePosition) {
  expect_named_error("few.xyz", "1 2 3 4\n", "x y z",
                     "line 1: the given columns name 3 values ('x y z'), the line has 4");
  expect_named_error("many.xyz", "1 2 3\n", "x y z i", "line 1: the given columns name 4 values");
  expect_named_error("later.xyz", "1 2 3 4\n1 2 3\n", "x y z i",
                     "line 2: expected 4 values as on line 1, found 3");
  expect_named_error("where.xyz", "1 2 3 4\n", "a b c d", "name no x, y and z");
  expect_named_error("twice.xyz", "1 2 3 4\n", "x y z X",
                     "the given columns name the column 'X' twice");
  expect_named_error("empty.csv", "1,2,3,4\n", "x,y,,z", "hold an empty name");
  // Without x y z the first three columns are the position: not when they are named colours
  // or normals (the colours had been read as the position, two of them made up as 0).
  expect_named_error("seven.txt", "1 2 3 4 5 6 7\n", "i r g b nx ny nz", "name no x, y and z");
  expect_named_error("seven.txt", "1 2 3 4 5 6 7\n", "nx ny nz a b c d", "name no x, y and z");
  EXPECT_EQ(read_named("enh.txt", "1 2 3 4 5 6\n", "e n h r g b").positions.at(0),
            Eigen::Vector3d(1, 2, 3));
  // Two names of one channel or coordinate: one column would be lost.
  expect_named_error("rr.txt", "1 2 3 4 5 6 7\n", "x y z r g b red",
                     "the given columns name red twice ('r' and 'red')");
  expect_named_error("nn.txt", "1 2 3 0 0 1 1\n", "x y z nx ny nz nz",
                     "the given columns name the column 'nz' twice");
  expect_named_error("n2.txt", "1 2 3 0 0 1 0 0 1\n", "x y z nx ny nz normal_x normal_y normal_z",
                     "the given columns name the normals twice (nx and normal_x)");
  expect_text_error("rr.csv", "x,y,z,r,g,b,Red\n1,2,3,4,5,6,7\n",
                    "line 1: the header names red twice ('r' and 'Red')");
  expect_named_error("bad.xyz", "1 2 3 four\n", "x y z i", "line 1: non-number 'four'");
  // Another format names its own fields: refused, not ignored.
  TempDir dir;
  const auto ply = dir / "a.ply";
  write_text(ply,
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float "
             "y\nproperty float z\nend_header\n1 2 3\n");
  EXPECT_NO_THROW(read_point_cloud(ply));
  expect_io_message(io_error_of([&] { read_point_cloud(ply, io::ReadOptions{"x y z"}); }), ply,
                    "column names ('x y z') are for a text file without a header; a .ply file");
  expect_io_message(io_error_of([&] { io::check_read_options(ply, io::ReadOptions{"x y z"}); }),
                    ply, "are for a text file");
  EXPECT_NO_THROW(io::check_read_options(dir / "b.xyz", io::ReadOptions{"x y z"}));
}

TEST(TextReader, ColoursOutOfByteRangeAreNotBytes) {
  // 0-255 colours in an Open3D .xyzrgb (which wants [0, 1]) were multiplied by 255 and wrapped.
  const PointCloud wide = read_text("wide.xyzrgb", "1 2 3 255 0 128\n");
  EXPECT_EQ(wide.find_scalar("red")->values, (std::vector<double>{255}));
  EXPECT_EQ(wide.find_scalar("blue")->type, ScalarType::uint8);
  EXPECT_EQ(read_text("unit.xyzrgb", "1 2 3 1 0 0.5\n").find_scalar("blue")->values,
            (std::vector<double>{128}));
  // 16-bit or negative colours stay as they are, float32 (they were clamped or wrapped).
  const PointCloud pts = read_text("odd.pts", "1\n1 2 3 -100 65535 256 -1\n");
  EXPECT_EQ(pts.find_scalar("green")->type, ScalarType::float32);
  EXPECT_EQ(pts.find_scalar("green")->values, (std::vector<double>{256}));
}

TEST(TextReader, SixColumnsOfByteColoursAreColours) {
  // CloudCompare's "x y z r g b" without a header: the colours were read as normals.
  const PointCloud rgb = read_text("rgb.txt", "1 2 3 255 128 0\n2 3 4 10 20 30\n3 1 1 0 0 0\n");
  EXPECT_FALSE(rgb.has_normals());
  EXPECT_EQ(rgb.find_scalar("red")->values, (std::vector<double>{255, 10, 0}));
  EXPECT_EQ(rgb.find_scalar("blue")->values, (std::vector<double>{0, 30, 0}));
  EXPECT_EQ(rgb.find_scalar("green")->type, ScalarType::uint8);
  EXPECT_EQ(read_text("rgb.pts", "1\n1 2 3 9 9 9\n").find_scalar("red")->values,
            (std::vector<double>{9}));
  // Normals stay normals: unit ones with integer components, signed ones, and a named layout.
  EXPECT_TRUE(read_text("axes.xyz", "1 2 3 0 0 1\n4 5 6 1 0 0\n").has_normals());
  EXPECT_TRUE(read_text("signed.xyz", "1 2 3 0 0 -1\n4 5 6 2 0 0\n").has_normals());
  EXPECT_TRUE(read_text("fraction.xyz", "1 2 3 0 0 1\n4 5 6 2.5 3 0\n").has_normals());
  EXPECT_TRUE(read_text("named.xyzn", "1 2 3 7 8 9\n").has_normals());
  EXPECT_TRUE(read_text("big.xyz", "1 2 3 256 0 0\n").has_normals());
}

TEST(TextReader, ExcelsSeparatorLineNamesTheSeparator) {
  // "sep=;" was read as a header, then "x;y;z" as a non-number.
  const PointCloud semicolons = read_text("excel.csv", "sep=;\r\nx;y;z\r\n1,5;2;3\r\n");
  EXPECT_EQ(semicolons.positions.at(0), Eigen::Vector3d(1.5, 2, 3));
  // A tab: commas are decimal points, also in a line that would be ambiguous.
  EXPECT_EQ(read_text("tab.txt", "sep=\t\n1,5\t2\t3\n").positions.at(0),
            Eigen::Vector3d(1.5, 2, 3));
  // A comma: commas separate, where the data alone reads decimal commas.
  const PointCloud commas = read_text("comma.csv", "SEP=,\n1,5 2,25 3,-5\n");
  ASSERT_EQ(commas.size(), 1u);
  EXPECT_EQ(commas.positions.at(0), Eigen::Vector3d(1, 5, 2));
  EXPECT_EQ(commas.normals.at(0), Eigen::Vector3d(25, 3, -5));
  expect_text_error("pipe.csv", "sep=|\n1|2|3\n", "line 1: the separator '|' is not read");
  // Only the first line is the hint.
  expect_text_error("late.csv", "1;2;3\nsep=;\n",
                    "line 2: expected 3 values as on line 1, found 1");
}

TEST(TextReaderErrors, AGroupingInAFileOfDecimalCommasIsRefused) {
  // "1.234" was read as 1.234 where the file's other values show a German grouping.
  expect_text_error("grouped.csv", "1,5;2;3\n1.234;5;6\n",
                    "line 2: line 1 has a decimal comma and line 2 the value '1.234', a "
                    "thousands grouping or a decimal point");
  expect_text_error("grouped.txt", "1,5\t2\t3\n\n-12.345\t2\t3\n",
                    "line 1 has a decimal comma and line 3 the value '-12.345'");
  // A '.' that no grouping makes is a decimal point, beside decimal commas too.
  EXPECT_EQ(read_text("mixed.csv", "1,5;2,5;3.25\n123456.5;1.2345;0.5\n").positions.at(1),
            Eigen::Vector3d(123456.5, 1.2345, 0.5));
  // Decimal points alone under ';' are read, as LibreOffice writes them.
  EXPECT_EQ(read_text("points.csv", "1.5;2.25;3\n").positions.at(0), Eigen::Vector3d(1.5, 2.25, 3));
}

TEST(TextReader, ClassicMacLineEnds) {
  // CR alone: it was one line, a point and a normal.
  const PointCloud cr = read_text("mac.xyz", "1 2 3\r4 5 6\r");
  ASSERT_EQ(cr.size(), 2u);
  EXPECT_FALSE(cr.has_normals());
}

TEST(TextReader, AFirstLineCountIsReadAndAHeaderBeforeItKept) {
  // CloudCompare's "point count" option writes the count after its header.
  const PointCloud counted =
      read_text("count.txt", "//X,Y,Z,R,G,B\n2\n1,2,3,255,0,0\n4,5,6,0,0,9\n");
  ASSERT_EQ(counted.size(), 2u);
  EXPECT_FALSE(counted.has_normals());
  EXPECT_EQ(counted.find_scalar("blue")->values, (std::vector<double>{0, 9}));
  expect_text_error("short.txt", "3\n1 2 3\n", "line 1: the count line declares 3 points");
  // In a .pts too the header names the columns (R, G, B were read as normals).
  const PointCloud pts = read_text("named.pts", "//X,Y,Z,R,G,B\n1\n1.5,2,3,255,0,0\n");
  EXPECT_FALSE(pts.has_normals());
  EXPECT_EQ(pts.find_scalar("red")->values, (std::vector<double>{255}));
  // Only a .pts has a count line before each of several scans.
  expect_text_error("scans.txt", "1\n1 2 3\n1\n4 5 6\n", "line 3: expected 3 values");
}

TEST(TextReaderErrors, Utf16IsRefusedByName) {
  expect_text_error("utf16.txt",
                    std::string("\xFF\xFE"
                                "1\0 \0"
                                "2\0",
                                8),
                    "UTF-16 text");
}

TEST(TextReader, SkipsACsvHeaderOnlyOnTheFirstDataLine) {
  const PointCloud plain = read_text("header.csv", "x,y,z\n1,2,3\n");
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(plain.positions[0], Eigen::Vector3d(1, 2, 3));

  const PointCloud normals = read_text(
      "header_normals.txt", "# comment first\n\"X\", \"Y\", Z, nx, ny, nz\n1,2,3,0,1,0\n");
  ASSERT_EQ(normals.size(), 1u);
  EXPECT_EQ(normals.normals[0], Eigen::Vector3d(0, 1, 0));

  expect_text_error("late_header.csv", "1,2,3\nx,y,z\n", "line 2: non-number 'x'");
  expect_text_error("mixed_header.csv", "x,1,2\n1,2,3\n", "line 1: non-number 'x'");
}

TEST(TextReader, AHeaderNamingXYZSaysWhatEachColumnIs) {
  // CloudCompare's "//X,Y,Z,R,G,B": six columns were read as normals (the colours became
  // normals of length 286, and the diff method used them).
  const PointCloud rgb = read_text("cc.txt", "//X,Y,Z,R,G,B\n1,2,3,255,128,0\n4,5,6,1,2,3\n");
  ASSERT_EQ(rgb.size(), 2u);
  EXPECT_FALSE(rgb.has_normals());
  ASSERT_NE(rgb.find_scalar("red"), nullptr);
  EXPECT_EQ(rgb.find_scalar("red")->type, ScalarType::uint8);
  EXPECT_EQ(rgb.find_scalar("green")->values, (std::vector<double>{128, 2}));
  EXPECT_EQ(rgb.positions[1], Eigen::Vector3d(4, 5, 6));
  // Columns in any order, by name; other names are float64 scalars; the normals by nx ny nz.
  const PointCloud named =
      read_text("named.csv", "z,intensity,y,Nx,x,Ny,Nz,gps_time\n3,7,2,0,1,0,1,1700000000.25\n");
  ASSERT_EQ(named.size(), 1u);
  EXPECT_EQ(named.positions[0], Eigen::Vector3d(1, 2, 3));
  ASSERT_TRUE(named.has_normals());
  EXPECT_EQ(named.normals[0], Eigen::Vector3d(0, 0, 1));
  ASSERT_NE(named.find_scalar("gps_time"), nullptr);
  EXPECT_EQ(named.find_scalar("gps_time")->values[0], 1700000000.25);
  EXPECT_EQ(named.find_scalar("gps_time")->type, ScalarType::float64);
  EXPECT_EQ(named.find_scalar("intensity")->values[0], 7.0);
  // Colours in [0, 1] are kept as they are (float32), not rounded to bytes.
  const PointCloud unit = read_text("unit.csv", "x,y,z,red,green,blue\n1,2,3,0.5,0.25,1\n");
  EXPECT_EQ(unit.find_scalar("red")->type, ScalarType::float32);
  EXPECT_EQ(unit.find_scalar("red")->values[0], 0.5);
  // A UTF-8 byte order mark first (Windows tools) is skipped, as the header after it works.
  EXPECT_EQ(read_text("bom.xyz",
                      "\xEF\xBB\xBF"
                      "0.5 2 3\n")
                .positions[0],
            Eigen::Vector3d(0.5, 2, 3));
  EXPECT_TRUE(read_text("bom.csv",
                        "\xEF\xBB\xBF"
                        "x,y,z,nx,ny,nz\n1,2,3,0,0,1\n")
                  .has_normals());
  // A "//" comment that is no header (other count, or no x y z) stays a comment.
  const PointCloud comment = read_text("comment.xyz", "// exported by a tool\n1 2 3 0 0 1\n");
  EXPECT_TRUE(comment.has_normals());
  // A header without x y z is skipped as before; a line that does not match it is an error.
  EXPECT_EQ(read_text("abc.csv", "a,b,c\n1,2,3\n").positions[0], Eigen::Vector3d(1, 2, 3));
  expect_text_error("short.csv", "x,y,z,red,green,blue\n1,2,3,4\n",
                    "line 2: expected 6 values as on line 1, found 4");
  expect_text_error("twice.csv", "x,y,z,x\n1,2,3,4\n", "the header names the column 'x' twice");
}

TEST(TextReader, EveryTextExtensionIsRecognisedCaseInsensitively) {
  for (const char* name :
       {"a.xyz", "b.txt", "c.csv", "d.pts", "e.pwn", "f.asc", "G.XYZ", "h.Csv"}) {
    EXPECT_EQ(read_text(name, "1 2 3\n").positions.at(0), Eigen::Vector3d(1, 2, 3)) << name;
  }
}

TEST(TextReaderErrors, ColumnCounts) {
  expect_text_error("four.xyz", "# c\n1 2 3 4\n",
                    "line 2: expected 3 or 6 values (x y z [nx ny nz | r g b]; other columns are "
                    "read by their names, from a header line such as \"x y z intensity\" or "
                    "from --columns), found 4");
  expect_text_error("two.xyz", "1 2\n", "line 1: expected 3 or 6 values");
  expect_text_error("seven.xyz", "1 2 3 4 5 6 7\n", "found 7");
  expect_text_error("ragged.xyz", "1 2 3\n\n4 5 6\n7 8 9 0 0 1\n",
                    "line 4: expected 3 values as on line 1, found 6");
  expect_text_error("ragged6.xyz", "1 2 3 0 0 1\n4 5 6\n",
                    "line 2: expected 6 values as on line 1");
}

TEST(TextReaderErrors, BadNumbers) {
  expect_text_error("word.xyz", "1 2 3\n4 5 6\n7 8 9\n1 2 3\n1 two 3\n",
                    "line 5: non-number 'two'");
  expect_text_error("suffix.xyz", "1 2 3m\n", "line 1: non-number '3m'");
  expect_text_error("plusminus.xyz", "1 2 +-3\n", "non-number '+-3'");
  expect_text_error("inline_comment.xyz", "1 2 3 # note\n", "line 1: expected 3 or 6 values");
  expect_text_error("nan.xyz", "1 2 3\nnan 2 3\n", "line 2: non-finite coordinate");
  expect_text_error("inf.xyz", "1 2 3\n\n1 2 -inf\n", "line 3: non-finite coordinate");
  expect_text_error("overflow.xyz", "1 2 1e999\n", "line 1: non-number '1e999'");
  // 1e390 with a negative exponent is large, not tiny.
  expect_text_error("big.xyz", "1 2 1" + std::string(400, '0') + "e-10\n", "non-number");
}

TEST(TextReaderErrors, NoPoints) {
  expect_text_error("comments.xyz", "# nothing\n\n// here\n", "contains no points");
  expect_text_error("header_only.csv", "x,y,z\n", "contains no points");
  expect_text_error("blank.xyz", "\n\n  \n", "contains no points");
}

TEST(TextRealData, ReadsKitten) {
  const auto path = shared_file("points/kitten.xyz");
  if (path.empty()) GTEST_SKIP() << "../shared/data/points/kitten.xyz is absent";
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 5210u);
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(-0.0721898, -0.159749, -0.108444));
  EXPECT_EQ(cloud.normals[0], Eigen::Vector3d(0.340472, 0.937712, -0.0690972));
  for (const Eigen::Vector3d& n : cloud.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-3);
}

TEST(TextRealData, ReadsCube) {
  const auto path = shared_file("points/cube.pwn");
  if (path.empty()) GTEST_SKIP() << "../shared/data/points/cube.pwn is absent";
  const PointCloud cloud = read_point_cloud(path);
  ASSERT_EQ(cloud.size(), 50000u);
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3d(0.5, 0.0441081, 0.196315));
  EXPECT_EQ(cloud.normals[2], Eigen::Vector3d(1, 0, 0));
  for (const Eigen::Vector3d& p : cloud.positions) ASSERT_LE(p.cwiseAbs().maxCoeff(), 0.5 + 1e-9);
}

}  // namespace
}  // namespace vbnoise::test
