#include "rover/bench/io/point_cloud.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rover/bench/common/input_error.h"
#include "rover/scenarios/memory_limit.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

// ---- Independent byte builders: the files below are built by hand, not with the code under test.

void PutLE(std::string& s, uint64_t bits, int bytes) {
  for (int i = 0; i < bytes; ++i) s += static_cast<char>((bits >> (8 * i)) & 0xff);
}
void PutBE(std::string& s, uint64_t bits, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) s += static_cast<char>((bits >> (8 * i)) & 0xff);
}
void F32(std::string& s, float v) { PutLE(s, std::bit_cast<uint32_t>(v), 4); }
void F64(std::string& s, double v) { PutLE(s, std::bit_cast<uint64_t>(v), 8); }

// LZF encoder pieces, straight from the format: literal run 000LLLLL (L + 1 bytes follow);
// back-reference LLLooooo oooooooo (length L + 2, L < 7) or 111ooooo LLLLLLLL oooooooo
// (length L + 9), starting o + 1 bytes before the end of the output.
void LzfLiteral(std::string& s, std::string_view bytes) {
  while (!bytes.empty()) {
    const size_t n = std::min<size_t>(bytes.size(), 32);
    s += static_cast<char>(n - 1);
    s.append(bytes.substr(0, n));
    bytes.remove_prefix(n);
  }
}
void LzfBackReference(std::string& s, size_t length, size_t distance) {
  while (length > 0) {
    const size_t n = std::min<size_t>(length, 264);
    const size_t l = n - 2;
    const size_t o = distance - 1;
    if (l < 7) {
      s += static_cast<char>((l << 5) | (o >> 8));
    } else {
      s += static_cast<char>((7 << 5) | (o >> 8));
      s += static_cast<char>(l - 7);
    }
    s += static_cast<char>(o & 0xff);
    length -= n;
  }
}

class PointCloudTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::path(::testing::TempDir()) /
           ("rover_point_cloud_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  fs::path Write(const std::string& name, std::string_view bytes) {
    const fs::path path = dir_ / name;
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    EXPECT_TRUE(out.good()) << path;
    return path;
  }

  // The InputError message of reading `path`; fails the test when nothing is thrown.
  static std::string ReadError(const fs::path& path) {
    try {
      ReadPointCloud(path);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError reading " << path;
    return "";
  }

  fs::path dir_;
};

void ExpectPoint(const rover::Point& p, double x, double y, double z, double t) {
  EXPECT_EQ(p.x, x);
  EXPECT_EQ(p.y, y);
  EXPECT_EQ(p.z, z);
  EXPECT_EQ(p.t, t);
}

// ---------------------------------------------------------------------------------------------
// PCD

TEST_F(PointCloudTest, PcdAsciiUsesXyzAndTimeAndSkipsMultiValueFields) {
  const fs::path path = Write("scan.pcd",
                              "# .PCD v0.7 - Point Cloud Data file format\n"
                              "VERSION 0.7\n"
                              "FIELDS x y normal z intensity time\n"
                              "SIZE 4 4 4 4 4 8\n"
                              "TYPE F F F F F F\n"
                              "COUNT 1 1 3 1 1 1\n"
                              "WIDTH 2\n"
                              "HEIGHT 2\n"
                              "VIEWPOINT 0 0 0 1 0 0 0\n"
                              "POINTS 4\n"
                              "DATA ascii\n"
                              "1 2 9 9 9 3 nan 0.5\n"
                              "-1.25 +2.5e1 0 0 0 3e-2 7 100.125\r\n"
                              "\n"
                              "4 5 1 1 1 6 0 -1\n"
                              "7 8 1 1 1 9 0 2\n");
  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_EQ(cloud.stats.format, "pcd-ascii");
  EXPECT_EQ(cloud.stats.points_read, 4);
  EXPECT_EQ(cloud.stats.dropped_nonfinite, 0);  // the NaN intensity is not used
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 4u);
  ExpectPoint(cloud.points[0], 1, 2, 3, 0.5);
  ExpectPoint(cloud.points[1], -1.25, 25, 0.03, 100.125);
  ExpectPoint(cloud.points[2], 4, 5, 6, -1);
  ExpectPoint(cloud.points[3], 7, 8, 9, 2);
}

TEST_F(PointCloudTest, PcdWithoutTimeFieldGivesZeroTimeAndDefaults) {
  // No COUNT, no HEIGHT, no POINTS: COUNT 1, HEIGHT 1 and POINTS = WIDTH.
  const fs::path path = Write("notime.PCD",
                              "VERSION .7\n"
                              "FIELDS z y x\n"
                              "SIZE 8 8 8\n"
                              "TYPE F F F\n"
                              "WIDTH 1\n"
                              "DATA ascii\n"
                              "3 2 1\n");
  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_FALSE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 1u);
  ExpectPoint(cloud.points[0], 1, 2, 3, 0);
}

TEST_F(PointCloudTest, PcdBinaryWithRgbAndCountAboveOne) {
  std::string f =
      "# .PCD v0.7\n"
      "VERSION 0.7\n"
      "FIELDS rgb x y z normal t\n"
      "SIZE 4 8 4 2 4 8\n"
      "TYPE U F F I F F\n"
      "COUNT 1 1 1 1 3 1\n"
      "WIDTH 2\n"
      "HEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS 2\n"
      "DATA binary\n";
  // Point 0, 38 bytes: rgb, x (double), y (float), z (int16), normal[3], t.
  PutLE(f, 0x00ff00ff, 4);
  F64(f, 1.5);
  F32(f, -2.25f);
  PutLE(f, static_cast<uint16_t>(int16_t{-7}), 2);
  F32(f, 9.0f);
  F32(f, 9.0f);
  F32(f, 9.0f);
  F64(f, 0.125);
  // Point 1.
  PutLE(f, 0x12345678, 4);
  F64(f, -1e6);
  F32(f, 0.5f);
  PutLE(f, 300, 2);
  F32(f, std::numeric_limits<float>::quiet_NaN());  // unused field: never drops the point
  F32(f, 1.0f);
  F32(f, 1.0f);
  F64(f, 1700000000.25);
  const fs::path path = Write("rgb.pcd", f);
  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_EQ(cloud.stats.format, "pcd-binary");
  EXPECT_EQ(cloud.stats.points_read, 2);
  EXPECT_EQ(cloud.stats.dropped_nonfinite, 0);
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 1.5, -2.25, -7, 0.125);
  ExpectPoint(cloud.points[1], -1e6, 0.5, 300, 1700000000.25);
}

TEST_F(PointCloudTest, PcdBinaryIntegerTypesAndPadding) {
  std::string f =
      "VERSION 0.7\n"
      "FIELDS x y _ z timestamp\n"
      "SIZE 1 4 1 8 8\n"
      "TYPE I U U I U\n"
      "COUNT 1 1 3 1 1\n"
      "WIDTH 1\n"
      "HEIGHT 2\n"
      "POINTS 2\n"
      "DATA binary\n";
  PutLE(f, static_cast<uint8_t>(int8_t{-5}), 1);
  PutLE(f, 4000000000u, 4);
  f += "abc";
  PutLE(f, static_cast<uint64_t>(int64_t{-1234567890123}), 8);
  PutLE(f, 1700000000ull, 8);
  PutLE(f, 127, 1);
  PutLE(f, 0, 4);
  f += "xyz";
  PutLE(f, 42, 8);
  PutLE(f, uint64_t{1} << 40, 8);
  const PointCloud cloud = ReadPointCloud(Write("ints.pcd", f));
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], -5, 4000000000.0, -1234567890123.0, 1700000000.0);
  ExpectPoint(cloud.points[1], 127, 0, 42, 1099511627776.0);
}

TEST_F(PointCloudTest, PcdBinaryCompressedShortStreamWithLiteralsAndBackReferences) {
  // 4 points, FIELDS x y z intensity t; column-major payload of 4 * 21 = 84 bytes:
  // x[4] (16 B), y[4] (16 B), z[4] (16 B), intensity[4] (4 B), t[4] (32 B).
  std::string lzf;
  // x = 1, 2, 3, 4 as a literal run of 16 bytes: control byte 15.
  lzf += "\x0f";
  lzf += std::string("\x00\x00\x80\x3f\x00\x00\x00\x40\x00\x00\x40\x40\x00\x00\x80\x40", 16);
  // y = x: back-reference of 16 bytes from 16 back: 111 00000, 16 - 9 = 7, 16 - 1 = 15.
  lzf += std::string("\xe0\x07\x0f", 3);
  // z = 0.5 four times: literal of one float, then 12 bytes from 4 back (overlapping).
  lzf += std::string("\x03\x00\x00\x00\x3f", 5);
  lzf += std::string("\xe0\x03\x03", 3);
  // intensity = 7, 7, 7, 7: literal 07, then a short back-reference of 3 bytes from 1 back:
  // 001 00000, 0.
  lzf += std::string("\x00\x07", 2);
  lzf += std::string("\x20\x00", 2);
  // t = 100, 100.25, 100.5, 100.75 as a literal run of 32 bytes: control byte 31.
  lzf += "\x1f";
  lzf += std::string("\x00\x00\x00\x00\x00\x00\x59\x40", 8);
  lzf += std::string("\x00\x00\x00\x00\x00\x10\x59\x40", 8);
  lzf += std::string("\x00\x00\x00\x00\x00\x20\x59\x40", 8);
  lzf += std::string("\x00\x00\x00\x00\x00\x30\x59\x40", 8);
  std::string f =
      "VERSION 0.7\n"
      "FIELDS x y z intensity t\n"
      "SIZE 4 4 4 1 8\n"
      "TYPE F F F U F\n"
      "COUNT 1 1 1 1 1\n"
      "WIDTH 4\n"
      "HEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS 4\n"
      "DATA binary_compressed\n";
  PutLE(f, lzf.size(), 4);
  PutLE(f, 84, 4);
  f += lzf;
  const PointCloud cloud = ReadPointCloud(Write("compressed.pcd", f));
  EXPECT_EQ(cloud.stats.format, "pcd-binary_compressed");
  EXPECT_EQ(cloud.stats.points_read, 4);
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 4u);
  ExpectPoint(cloud.points[0], 1, 1, 0.5, 100);
  ExpectPoint(cloud.points[1], 2, 2, 0.5, 100.25);
  ExpectPoint(cloud.points[2], 3, 3, 0.5, 100.5);
  ExpectPoint(cloud.points[3], 4, 4, 0.5, 100.75);
}

TEST_F(PointCloudTest, PcdBinaryCompressedLongBackReferences) {
  // 80 points, x = i / 4, y = x (back-references 320 bytes back, so the offset's high bits
  // are used, split at the maximum length 264), z = -2 (overlapping back-references).
  constexpr int kN = 80;
  std::string x_bytes;
  for (int i = 0; i < kN; ++i) F32(x_bytes, static_cast<float>(i) / 4.0f);
  std::string lzf;
  LzfLiteral(lzf, x_bytes);
  LzfBackReference(lzf, 4 * kN, 4 * kN);
  std::string minus_two;
  F32(minus_two, -2.0f);
  LzfLiteral(lzf, minus_two);
  LzfBackReference(lzf, 4 * kN - 4, 4);
  ASSERT_EQ(static_cast<unsigned char>(lzf[330]), 0xe1);  // 111 00001: offset 319 >> 8 = 1
  std::string f =
      "VERSION 0.7\n"
      "FIELDS x y z\n"
      "SIZE 4 4 4\n"
      "TYPE F F F\n"
      "COUNT 1 1 1\n"
      "WIDTH 80\n"
      "HEIGHT 1\n"
      "POINTS 80\n"
      "DATA binary_compressed\n";
  PutLE(f, lzf.size(), 4);
  PutLE(f, 12 * kN, 4);
  f += lzf;
  const PointCloud cloud = ReadPointCloud(Write("long.pcd", f));
  EXPECT_FALSE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), static_cast<size_t>(kN));
  for (int i = 0; i < kN; ++i) {
    SCOPED_TRACE(i);
    ExpectPoint(cloud.points[i], i / 4.0, i / 4.0, -2, 0);
  }
}

std::string CompressedPcd(int points, uint32_t uncompressed, std::string_view lzf) {
  std::string f = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                  std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) +
                  "\nDATA binary_compressed\n";
  PutLE(f, lzf.size(), 4);
  PutLE(f, uncompressed, 4);
  f += lzf;
  return f;
}

TEST_F(PointCloudTest, PcdBinaryCompressedCorruptStreamIsAnError) {
  // A back-reference 5 bytes back after 4 decoded bytes.
  std::string lzf = std::string("\x03\x00\x00\x80\x3f", 5);
  lzf += std::string("\xe0\x00\x04", 3);
  const std::string f = CompressedPcd(1, 12, lzf);
  const fs::path path = Write("corrupt.pcd", f);
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()), HasSubstr("LZF"),
                    HasSubstr("byte offset " + std::to_string(f.size() - lzf.size() + 5)),
                    HasSubstr("5 bytes back")));
}

TEST_F(PointCloudTest, PcdBinaryCompressedShortOutputIsAnError) {
  std::string lzf = std::string("\x03\x00\x00\x80\x3f", 5);  // 4 of the 12 bytes
  const fs::path path = Write("short.pcd", CompressedPcd(1, 12, lzf));
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()), HasSubstr("decodes to 4 bytes, expected")));
}

TEST_F(PointCloudTest, PcdBinaryCompressedImpossibleExpansionIsAnError) {
  // 1.2 MB claimed from 6 compressed bytes: more than LZF's 88-fold maximum.
  const fs::path path =
      Write("bomb.pcd", CompressedPcd(100000, 1200000, std::string("\x00\x01\xff\xff\x00\x00", 6)));
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()),
                    HasSubstr("6 compressed bytes cannot decode to the 1200000 bytes")));
}

TEST_F(PointCloudTest, PcdBinaryCompressedWrongUncompressedSizeIsAnError) {
  const fs::path path = Write("size.pcd", CompressedPcd(2, 12, "\x0b" + std::string(12, 'a')));
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()), HasSubstr("uncompressed size is 12 bytes"),
                    HasSubstr("expected 2 points x 12 bytes = 24")));
}

TEST_F(PointCloudTest, PcdBinaryCompressedTruncatedStreamIsAnError) {
  std::string f = CompressedPcd(1, 12, "\x0b" + std::string(12, 'a'));
  f.resize(f.size() - 5);
  const fs::path path = Write("cut.pcd", f);
  EXPECT_THAT(ReadError(path), AllOf(HasSubstr(path.string()), HasSubstr("truncated"),
                                     HasSubstr("13 compressed bytes"), HasSubstr("found 8")));
}

TEST_F(PointCloudTest, PcdNonFinitePointsAreDroppedAndCounted) {
  std::string f =
      "VERSION 0.7\nFIELDS x y z t\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      "WIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA binary\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float xs[5] = {1, nan, 3, 4, 5};
  const float zs[5] = {1, 2, 3, -inf, 5};
  const double ts[5] = {1, 2, std::numeric_limits<double>::infinity(), 4, 5};
  for (int i = 0; i < 5; ++i) {
    F32(f, xs[i]);
    F32(f, 10.0f);
    F32(f, zs[i]);
    F64(f, ts[i]);
  }
  const PointCloud cloud = ReadPointCloud(Write("nan.pcd", f));
  EXPECT_EQ(cloud.stats.points_read, 5);
  EXPECT_EQ(cloud.stats.dropped_nonfinite, 3);
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 1, 10, 1, 1);
  ExpectPoint(cloud.points[1], 5, 10, 5, 5);

  const PointCloud ascii = ReadPointCloud(
      Write("nan_ascii.pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4\nPOINTS 4\nDATA ascii\n"
            "nan 1 1\n1 inf 1\n1 1 -inf\n1 2 3\n"));
  EXPECT_EQ(ascii.stats.points_read, 4);
  EXPECT_EQ(ascii.stats.dropped_nonfinite, 3);
  ASSERT_EQ(ascii.points.size(), 1u);
  ExpectPoint(ascii.points[0], 1, 2, 3, 0);
}

TEST_F(PointCloudTest, PcdUnknownKeywordNamesFileAndLine) {
  const fs::path path = Write("bad.pcd",
                              "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nCOLOUR 1\n"
                              "SIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_THAT(ReadError(path), AllOf(HasSubstr(path.string() + ":4:"), HasSubstr("'COLOUR'"),
                                     HasSubstr("unknown PCD header keyword")));
}

TEST_F(PointCloudTest, PcdMissingZFieldIsAnError) {
  const fs::path path = Write("noz.pcd",
                              "VERSION 0.7\nFIELDS x y rgb\nSIZE 4 4 4\nTYPE F F U\nWIDTH 1\n"
                              "POINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_THAT(ReadError(path), AllOf(HasSubstr(path.string() + ":2:"), HasSubstr("no 'z' field"),
                                     HasSubstr("found x y rgb")));
}

TEST_F(PointCloudTest, PcdPointsNotMatchingWidthTimesHeightIsAnError) {
  const fs::path path = Write("points.pcd",
                              "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\n"
                              "HEIGHT 2\nPOINTS 9\nDATA ascii\n");
  EXPECT_THAT(ReadError(path), AllOf(HasSubstr(path.string() + ":7:"),
                                     HasSubstr("POINTS 9 does not match WIDTH * HEIGHT = 5 * 2 "
                                               "= 10")));
}

TEST_F(PointCloudTest, PcdTruncatedBinaryNamesPointsAndBytes) {
  std::string f =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\n"
      "DATA binary\n";
  const size_t header = f.size();
  f += std::string(30, '\0');  // 2.5 points
  const fs::path path = Write("cut.pcd", f);
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()), HasSubstr("byte offset " + std::to_string(header)),
                    HasSubstr("expected 3 points x 12 bytes = 36 bytes, found 30 bytes")));
}

TEST_F(PointCloudTest, PcdHeaderErrors) {
  struct Case {
    std::string text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
       ":3: SIZE lists 2 values, expected 3"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
       ":3: field 'z': expected SIZE 1, 2, 4 or 8, found '3'"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
       ":4: field 'z': TYPE F needs SIZE 4 or 8"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nDATA ascii\n1 2 3\n",
       ":4: field 'z': expected TYPE I, U or F, found 'Q'"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nWIDTH 1\nDATA ascii\n",
       ":5: field 'y': expected a COUNT >= 1, found '0'"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA zipped\n1 2 3\n",
       ":6: expected DATA ascii, binary or binary_compressed, found DATA 'zipped'"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n",
       ": PCD header ends at line 5 without a DATA line"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nWIDTH 1\nDATA ascii\n1 2 3\n",
       ": PCD header has no TYPE line"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH -1\nDATA ascii\n",
       ":5: expected WIDTH to be one integer >= 0, found '-1'"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nVIEWPOINT 0 0 0\n"
       "DATA ascii\n1 2 3\n",
       ":6: expected VIEWPOINT tx ty tz qw qx qy qz (7 numbers), found 3 values"},
      {"VERSION 0.7\nFIELDS x y z\nFIELDS x y z\n", ":3: duplicate FIELDS line (first on line 2)"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].text);
    const fs::path path = Write("h" + std::to_string(i) + ".pcd", cases[i].text);
    EXPECT_THAT(ReadError(path), HasSubstr(path.string() + cases[i].expected));
  }
}

TEST_F(PointCloudTest, PcdAsciiDataErrorsNameTheLine) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n";
  const fs::path few = Write("few.pcd", header + "1 2 3\n4 5\n");
  EXPECT_THAT(ReadError(few), HasSubstr(few.string() + ":9: expected 3 values per point"));
  EXPECT_THAT(ReadError(few), HasSubstr("found 2"));
  const fs::path word = Write("word.pcd", header + "1 2 3\n4 five 6\n");
  EXPECT_THAT(ReadError(word), AllOf(HasSubstr(word.string() + ":9: field 'y'"),
                                     HasSubstr("expected a number, found 'five'")));
  const fs::path lines = Write("lines.pcd", header + "1 2 3\n");
  EXPECT_THAT(ReadError(lines),
              AllOf(HasSubstr(lines.string()), HasSubstr("expected 2 points (POINTS 2)"),
                    HasSubstr("found 1 data lines")));
  const fs::path extra = Write("extra.pcd", header + "1 2 3\n4 5 6\n7 8 9\n");
  EXPECT_THAT(ReadError(extra), HasSubstr(extra.string() + ":10: data line beyond the 2 points"));
}

TEST_F(PointCloudTest, PcdWithZeroPointsIsAnEmptyCloud) {
  const PointCloud cloud =
      ReadPointCloud(Write("zero.pcd",
                           "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\n"
                           "HEIGHT 1\nPOINTS 0\nDATA binary_compressed\n"));
  EXPECT_EQ(cloud.stats.points_read, 0);
  EXPECT_TRUE(cloud.points.empty());
}

// ---------------------------------------------------------------------------------------------
// PLY

TEST_F(PointCloudTest, PlyAsciiWithFacesAfterVertices) {
  const fs::path path = Write("mesh.ply",
                              "ply\n"
                              "format ascii 1.0\n"
                              "comment made by hand\n"
                              "obj_info test\n"
                              "element vertex 3\n"
                              "property float x\n"
                              "property float y\n"
                              "property float z\n"
                              "property double time\n"
                              "property uchar red\n"
                              "element face 2\n"
                              "property list uchar int vertex_indices\n"
                              "end_header\n"
                              "0.5 1.5 -2.5 10.125 255\n"
                              "1 2 3 11 0\r\n"
                              "-1e-3 +4 5.25 12.5 7\n"
                              "3 0 1 2\n"
                              "4 0 1 2 0\n");
  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_EQ(cloud.stats.format, "ply-ascii");
  EXPECT_EQ(cloud.stats.points_read, 3);
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 3u);
  ExpectPoint(cloud.points[0], 0.5, 1.5, -2.5, 10.125);
  ExpectPoint(cloud.points[1], 1, 2, 3, 11);
  ExpectPoint(cloud.points[2], -0.001, 4, 5.25, 12.5);
}

TEST_F(PointCloudTest, PlyAsciiSkipsElementsBeforeVertexAndListsInVertex) {
  const PointCloud cloud = ReadPointCloud(Write("before.ply",
                                                "ply\r\n"
                                                "format ascii 1.0\r\n"
                                                "element camera 2\r\n"
                                                "property float f\r\n"
                                                "element vertex 2\r\n"
                                                "property list uchar int extra\r\n"
                                                "property int z\r\n"
                                                "property short y\r\n"
                                                "property char x\r\n"
                                                "end_header\r\n"
                                                "1.0\r\n"
                                                "2.0\r\n"
                                                "2 7 8 -3 4 5\r\n"
                                                "0 30 40 -50\r\n"));
  EXPECT_FALSE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 5, 4, -3, 0);
  ExpectPoint(cloud.points[1], -50, 40, 30, 0);
}

TEST_F(PointCloudTest, PlyBinaryLittleEndianWithAliasTypesAndFaces) {
  std::string f =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "element vertex 2\n"
      "property float64 x\n"
      "property float32 y\n"
      "property int16 z\n"
      "property float64 timestamp\n"
      "property uint8 intensity\n"
      "element face 1\n"
      "property list uint8 uint32 vertex_indices\n"
      "end_header\n";
  F64(f, -123.456);
  F32(f, 0.75f);
  PutLE(f, static_cast<uint16_t>(int16_t{-32768}), 2);
  F64(f, 5.5);
  PutLE(f, 200, 1);
  F64(f, 1e10);
  F32(f, -8.0f);
  PutLE(f, 32767, 2);
  F64(f, 6.5);
  PutLE(f, 1, 1);
  PutLE(f, 3, 1);
  PutLE(f, 0, 4);
  PutLE(f, 1, 4);
  PutLE(f, 1, 4);
  const PointCloud cloud = ReadPointCloud(Write("le.ply", f));
  EXPECT_EQ(cloud.stats.format, "ply-binary_little_endian");
  EXPECT_EQ(cloud.stats.points_read, 2);
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], -123.456, 0.75, -32768, 5.5);
  ExpectPoint(cloud.points[1], 1e10, -8, 32767, 6.5);
}

TEST_F(PointCloudTest, PlyBinaryBigEndianByteByByte) {
  std::string f =
      "ply\n"
      "format binary_big_endian 1.0\n"
      "element vertex 2\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property double t\n"
      "property short s\n"
      "element face 1\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  // Vertex 0: 1.0f, 2.5f, -3.0f, 10.25, short -2.
  f += std::string("\x3f\x80\x00\x00", 4);
  f += std::string("\x40\x20\x00\x00", 4);
  f += std::string("\xc0\x40\x00\x00", 4);
  f += std::string("\x40\x24\x80\x00\x00\x00\x00\x00", 8);
  f += std::string("\xff\xfe", 2);
  // Vertex 1: 0.5f, -0.25f, 100.0f, 0.125, short 1.
  f += std::string("\x3f\x00\x00\x00", 4);
  f += std::string("\xbe\x80\x00\x00", 4);
  f += std::string("\x42\xc8\x00\x00", 4);
  f += std::string("\x3f\xc0\x00\x00\x00\x00\x00\x00", 8);
  f += std::string("\x00\x01", 2);
  // Face: 3 indices.
  f += std::string("\x03\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x01", 13);
  const PointCloud cloud = ReadPointCloud(Write("be.ply", f));
  EXPECT_EQ(cloud.stats.format, "ply-binary_big_endian");
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 1, 2.5, -3, 10.25);
  ExpectPoint(cloud.points[1], 0.5, -0.25, 100, 0.125);
}

TEST_F(PointCloudTest, PlyBigEndianIntegerCoordinates) {
  std::string f =
      "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty int x\n"
      "property uint y\nproperty ushort z\nproperty uchar time\nend_header\n";
  PutBE(f, static_cast<uint32_t>(-100000), 4);
  PutBE(f, 4000000000u, 4);
  PutBE(f, 65535, 2);
  PutBE(f, 9, 1);
  const PointCloud cloud = ReadPointCloud(Write("int.ply", f));
  ASSERT_EQ(cloud.points.size(), 1u);
  ExpectPoint(cloud.points[0], -100000, 4000000000.0, 65535, 9);
}

TEST_F(PointCloudTest, PlyBinarySkipsListElementBeforeVertexAndReadsListsInVertex) {
  std::string f =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "element camera 1\n"
      "property list uchar float params\n"
      "property uchar id\n"
      "element vertex 2\n"
      "property float x\n"
      "property list uchar int extra\n"
      "property float y\n"
      "property float z\n"
      "property int t\n"
      "end_header\n";
  PutLE(f, 2, 1);
  F32(f, 1.0f);
  F32(f, 2.0f);
  PutLE(f, 5, 1);
  F32(f, 1.0f);
  PutLE(f, 1, 1);
  PutLE(f, 7, 4);
  F32(f, 2.0f);
  F32(f, 3.0f);
  PutLE(f, static_cast<uint32_t>(-4), 4);
  F32(f, 4.0f);
  PutLE(f, 0, 1);
  F32(f, 5.0f);
  F32(f, 6.0f);
  PutLE(f, 8, 4);
  const PointCloud cloud = ReadPointCloud(Write("lists.ply", f));
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 1, 2, 3, -4);
  ExpectPoint(cloud.points[1], 4, 5, 6, 8);

  f.resize(f.size() - 3);  // cut into the last vertex's t
  const fs::path cut = Write("lists_cut.ply", f);
  EXPECT_THAT(ReadError(cut), AllOf(HasSubstr(cut.string()),
                                    HasSubstr("truncated binary data in element vertex (entry 1 "
                                              "of 2): expected 4 more bytes, found 1")));
}

TEST_F(PointCloudTest, PlyNonFiniteVerticesAreDroppedAndCounted) {
  std::string f =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nproperty float t\nend_header\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float v[4][4] = {{1, 2, 3, 4}, {nan, 2, 3, 4}, {1, 2, 3, -inf}, {5, 6, 7, 8}};
  for (const auto& row : v) {
    for (float c : row) F32(f, c);
  }
  const PointCloud cloud = ReadPointCloud(Write("nan.ply", f));
  EXPECT_EQ(cloud.stats.points_read, 4);
  EXPECT_EQ(cloud.stats.dropped_nonfinite, 2);
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 1, 2, 3, 4);
  ExpectPoint(cloud.points[1], 5, 6, 7, 8);

  const PointCloud ascii = ReadPointCloud(
      Write("nan_ascii.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n1 2 3\nnan 2 3\n1 -inf 3\n"));
  EXPECT_EQ(ascii.stats.points_read, 3);
  EXPECT_EQ(ascii.stats.dropped_nonfinite, 2);
  ASSERT_EQ(ascii.points.size(), 1u);
  ExpectPoint(ascii.points[0], 1, 2, 3, 0);
}

TEST_F(PointCloudTest, PlyTruncatedBinaryNamesVerticesAndBytes) {
  std::string f =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  const size_t header = f.size();
  f += std::string(20, '\0');
  const fs::path path = Write("cut.ply", f);
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()), HasSubstr("byte offset " + std::to_string(header)),
                    HasSubstr("declares 3 vertices x 12 bytes = 36 bytes, found 20 bytes")));
}

TEST_F(PointCloudTest, PlyHeaderErrors) {
  struct Case {
    std::string text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"PLY\nformat ascii 1.0\n", ":1: expected the PLY magic line 'ply', found 'PLY'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float z\n"
       "end_header\n1 2\n",
       ":3: element vertex has no scalar property 'y' (expected x, y and z; found x z)"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nvertex_count 3\n",
       ":5: unknown PLY header keyword 'vertex_count'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\n",
       ":4: expected 'property <type> <name>'"},
      {"ply\nformat ascii 2.0\n",
       ":2: expected 'format ascii|binary_little_endian|binary_big_endian 1.0', found 'format "
       "ascii 2.0'"},
      {"ply\nformat ascii 1.0\nelement vertex many\n", ":3: expected 'element <name> <count>'"},
      {"ply\nformat ascii 1.0\nproperty float x\n", ":3: property before any element line"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n",
       ": PLY header ends at line 4 without an end_header line"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int idx\nend_header\n3 1 2 "
       "3\n",
       ": PLY header declares no 'element vertex'"},
      {"ply\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
       "end_header\n",
       ": PLY header has no format line"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].text);
    const fs::path path = Write("h" + std::to_string(i) + ".ply", cases[i].text);
    EXPECT_THAT(ReadError(path), HasSubstr(path.string() + cases[i].expected));
  }
}

TEST_F(PointCloudTest, PlyAsciiDataErrorsNameTheLine) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  const fs::path few = Write("few.ply", header + "1 2 3\n4 5\n");
  EXPECT_THAT(ReadError(few), AllOf(HasSubstr(few.string() + ":9: vertex 1"),
                                    HasSubstr("expected a value for property 'z'")));
  const fs::path word = Write("word.ply", header + "1 2 3\n4 5 six\n");
  EXPECT_THAT(ReadError(word),
              HasSubstr(word.string() + ":9: property 'z': expected a number, found 'six'"));
  const fs::path many = Write("many.ply", header + "1 2 3 4\n");
  EXPECT_THAT(ReadError(many), HasSubstr(many.string() + ":8: vertex 0: expected 3 values"));
  const fs::path lines = Write("lines.ply", header + "1 2 3\n");
  EXPECT_THAT(ReadError(lines), AllOf(HasSubstr(lines.string()),
                                      HasSubstr("element vertex declares 2 entries, the file "
                                                "ends after 1")));
}

// ---------------------------------------------------------------------------------------------
// Text

TEST_F(PointCloudTest, TextWhitespaceCommasCommentsAndTimes) {
  const fs::path path = Write("cloud.xyz",
                              "# a comment\n"
                              "   # an indented comment\n"
                              "\n"
                              "1 2 3\n"
                              "4.5,5.5,6.5,7.5\r\n"
                              "\t-1e2 , +2.5e-1\t3   \r\n"
                              "   \t\n"
                              "7 8 9 10");
  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_EQ(cloud.stats.format, "xyz");
  EXPECT_EQ(cloud.stats.points_read, 4);
  EXPECT_EQ(cloud.stats.dropped_nonfinite, 0);
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 4u);
  ExpectPoint(cloud.points[0], 1, 2, 3, 0);
  ExpectPoint(cloud.points[1], 4.5, 5.5, 6.5, 7.5);
  ExpectPoint(cloud.points[2], -100, 0.25, 3, 0);
  ExpectPoint(cloud.points[3], 7, 8, 9, 10);
}

TEST_F(PointCloudTest, TextCsvTxtAndNoExtension) {
  for (const char* name : {"points.csv", "points.txt", "points"}) {
    SCOPED_TRACE(name);
    const PointCloud cloud = ReadPointCloud(Write(name, "0.125,-0.25,1e3\n-5, 6, 7\n"));
    EXPECT_EQ(cloud.stats.format, "xyz");
    EXPECT_FALSE(cloud.stats.has_time);
    ASSERT_EQ(cloud.points.size(), 2u);
    ExpectPoint(cloud.points[0], 0.125, -0.25, 1000, 0);
    ExpectPoint(cloud.points[1], -5, 6, 7, 0);
  }
}

TEST_F(PointCloudTest, TextNonFinitePointsAreDroppedAndCounted) {
  const PointCloud cloud = ReadPointCloud(
      Write("nan.xyz", "1 2 3 4\nnan 2 3\n1 inf 3\n1 2 -inf\n1 2 3 NaN\n1e999 0 0\n5 6 7 8\n"));
  EXPECT_EQ(cloud.stats.points_read, 7);
  EXPECT_EQ(cloud.stats.dropped_nonfinite, 5);
  ASSERT_EQ(cloud.points.size(), 2u);
  ExpectPoint(cloud.points[0], 1, 2, 3, 4);
  ExpectPoint(cloud.points[1], 5, 6, 7, 8);
}

TEST_F(PointCloudTest, TextLineWithTooFewNumbersNamesFileAndLine) {
  const fs::path path = Write("few.xyz", "# header\n1 2 3\n\n4 5\n");
  EXPECT_THAT(ReadError(path),
              HasSubstr(path.string() + ":4: expected 3 or 4 numbers (x y z [t]), found 2"));
}

TEST_F(PointCloudTest, TextLineWithTooManyNumbersIsAnError) {
  const fs::path path = Write("many.txt", "1 2 3 4 5\n");
  EXPECT_THAT(ReadError(path),
              HasSubstr(path.string() + ":1: expected 3 or 4 numbers (x y z [t]), found 5"));
}

TEST_F(PointCloudTest, TextNonNumberNamesTheToken) {
  const fs::path path = Write("word.csv", "1,2,3\n4,5,abc\n");
  EXPECT_THAT(ReadError(path),
              HasSubstr(path.string() + ":2: expected a number (x y z [t]), found 'abc'"));
  const fs::path header = Write("header.csv", "x,y,z\n1,2,3\n");
  EXPECT_THAT(ReadError(header), HasSubstr(header.string() + ":1: expected a number"));
  const fs::path sign = Write("sign.xyz", "1 2 +-3\n");
  EXPECT_THAT(ReadError(sign), HasSubstr(sign.string() + ":1: expected a number (x y z [t]), "
                                                         "found '+-3'"));
}

TEST_F(PointCloudTest, TextEmptyCommaFieldIsAnError) {
  const fs::path path = Write("empty.csv", "1,,2,3\n");
  EXPECT_THAT(ReadError(path), HasSubstr(path.string() + ":1: empty field at column 3"));
}

TEST_F(PointCloudTest, TextWithOnlyCommentsIsAnError) {
  const fs::path path = Write("comments.xyz", "# nothing\n\n   \n");
  EXPECT_THAT(ReadError(path), AllOf(HasSubstr(path.string()), HasSubstr("no points")));
}

// ---------------------------------------------------------------------------------------------
// Files

TEST_F(PointCloudTest, MissingFileIsAnError) {
  const fs::path path = dir_ / "absent.pcd";
  EXPECT_THAT(ReadError(path),
              AllOf(HasSubstr(path.string()), HasSubstr("cannot open"), HasSubstr("No such file")));
}

TEST_F(PointCloudTest, DirectoryIsAnError) {
  const fs::path path = dir_ / "folder.ply";
  fs::create_directories(path);
  EXPECT_THAT(ReadError(path), AllOf(HasSubstr(path.string()), HasSubstr("directory")));
}

TEST_F(PointCloudTest, EmptyFileIsAnErrorInEveryFormat) {
  for (const char* name : {"empty.pcd", "empty.ply", "empty.xyz", "empty"}) {
    const fs::path path = Write(name, "");
    EXPECT_THAT(ReadError(path), HasSubstr(path.string() + ": file is empty"));
  }
}

TEST_F(PointCloudTest, ContentDecidesForUnknownExtensions) {
  const PointCloud ply =
      ReadPointCloud(Write("mesh.dat",
                           "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                           "property float y\nproperty float z\nend_header\n1 2 3\n"));
  EXPECT_EQ(ply.stats.format, "ply-ascii");
  ASSERT_EQ(ply.points.size(), 1u);
  ExpectPoint(ply.points[0], 1, 2, 3, 0);
  const PointCloud pcd =
      ReadPointCloud(Write("scan",
                           "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
                           "WIDTH 1\nPOINTS 1\nDATA ascii\n4 5 6\n"));
  EXPECT_EQ(pcd.stats.format, "pcd-ascii");
  ASSERT_EQ(pcd.points.size(), 1u);
  ExpectPoint(pcd.points[0], 4, 5, 6, 0);
}

// ---------------------------------------------------------------------------------------------
// Writing

TEST_F(PointCloudTest, WritePcdRoundTrip) {
  const std::vector<PcdPoint> points = {
      {1.0f, -2.0f, 0.1f, 0.5f, 0x0102, 0.5},
      {-1e-3f, 3.25f, 1000.5f, 7.0f, 15, 1700000000.123456},
      {0.0f, 0.0f, -0.0f, 0.0f, 65535, -1.0},
  };
  const PcdViewpoint viewpoint{1.5, -2, 0.25, 0.5, 0.5, 0.5, 0.5};
  const fs::path path = dir_ / "scan_0001.pcd";
  WritePcd(path, points, viewpoint);
  EXPECT_FALSE(fs::exists(dir_ / "scan_0001.pcd.tmp"));

  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS x y z intensity ring t\n"
      "SIZE 4 4 4 4 2 8\n"
      "TYPE F F F F U F\n"
      "COUNT 1 1 1 1 1 1\n"
      "WIDTH 3\n"
      "HEIGHT 1\n"
      "VIEWPOINT 1.5 -2 0.25 0.5 0.5 0.5 0.5\n"
      "POINTS 3\n"
      "DATA binary\n";
  ASSERT_EQ(bytes.size(), header.size() + 3 * 26);
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  // Point 0, by hand: x = 1.0f, y = -2.0f, then ring 0x0102 and t = 0.5 little-endian.
  EXPECT_EQ(bytes.substr(header.size(), 8), std::string("\x00\x00\x80\x3f\x00\x00\x00\xc0", 8));
  EXPECT_EQ(bytes.substr(header.size() + 16, 10),
            std::string("\x02\x01\x00\x00\x00\x00\x00\x00\xe0\x3f", 10));

  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_EQ(cloud.stats.format, "pcd-binary");
  EXPECT_EQ(cloud.stats.points_read, 3);
  EXPECT_TRUE(cloud.stats.has_time);
  ASSERT_EQ(cloud.points.size(), 3u);
  for (size_t i = 0; i < points.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectPoint(cloud.points[i], points[i].x, points[i].y, points[i].z, points[i].t);
  }
}

TEST_F(PointCloudTest, WritePcdReplacesAnExistingFileAndWritesEmptyScans) {
  const fs::path path = Write("scan.pcd", "old contents");
  WritePcd(path, {}, PcdViewpoint{});
  const PointCloud cloud = ReadPointCloud(path);
  EXPECT_EQ(cloud.stats.format, "pcd-binary");
  EXPECT_EQ(cloud.stats.points_read, 0);
  EXPECT_TRUE(cloud.points.empty());
}

TEST_F(PointCloudTest, WritePcdManyPointsSpansWriteChunks) {
  std::vector<PcdPoint> points(100003);
  for (size_t i = 0; i < points.size(); ++i) {
    const float f = static_cast<float>(i);
    points[i] = {
        f, -f, f * 0.5f, 1.0f, static_cast<uint16_t>(i % 64), 0.001 * static_cast<double>(i)};
  }
  const fs::path path = dir_ / "big.pcd";
  WritePcd(path, points, PcdViewpoint{});
  const PointCloud cloud = ReadPointCloud(path);
  ASSERT_EQ(cloud.points.size(), points.size());
  for (size_t i : {size_t{0}, size_t{32767}, size_t{32768}, size_t{65536}, size_t{100002}}) {
    SCOPED_TRACE(i);
    ExpectPoint(cloud.points[i], points[i].x, points[i].y, points[i].z, points[i].t);
  }
}

TEST_F(PointCloudTest, WritePcdFailureIsARuntimeErrorNotAnInputError) {
  const fs::path path = dir_ / "no_such_dir" / "scan.pcd";
  try {
    WritePcd(path, {}, PcdViewpoint{});
    ADD_FAILURE() << "no exception";
  } catch (const InputError& e) {
    ADD_FAILURE() << "InputError: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr("scan.pcd.tmp"), Not(HasSubstr("Success"))));
  }
  EXPECT_FALSE(fs::exists(path));
}

// ---------------------------------------------------------------------------------------------
// Hostile headers and coordinates (issue 11): bad input, never a wrap, a crash or a huge
// allocation; finite coordinates beyond the maps' range dropped and counted like NaN.

// A COUNT whose SIZE x COUNT wraps the point step to 0 (SIGFPE before) or past the data.
TEST_F(PointCloudTest, PcdCountThatOverflowsThePointStepIsAnErrorNamingTheLine) {
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z pad\nSIZE 4 4 4 4\nTYPE F F F U\n"
      "COUNT 1 1 1 4611686018427387901\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
  F32(pcd, 1), F32(pcd, 2), F32(pcd, 3);
  EXPECT_THAT(ReadError(Write("wrap.pcd", pcd)),
              AllOf(HasSubstr("wrap.pcd:5:"), HasSubstr("'pad': COUNT 4611686018427387901"),
                    HasSubstr("larger than 2^64 bytes")));
  std::string compressed =
      "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 768614336404564651\n"
      "WIDTH 4\nHEIGHT 1\nDATA binary_compressed\n";
  PutLE(compressed, 16, 4), PutLE(compressed, 16, 4);
  EXPECT_THAT(ReadError(Write("wrap_compressed.pcd", compressed)),
              AllOf(HasSubstr("wrap_compressed.pcd: byte offset"), HasSubstr("more than 2^64")));
}

// A 64-bit list length in a binary PLY: compared with the bytes left, not cast to size_t.
TEST_F(PointCloudTest, PlyListOfA64BitLengthIsTruncatedData) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
      "property list uint32 double n\nproperty float x\nproperty float y\nproperty float z\n"
      "end_header\n";
  PutLE(ply, 0xffffffffu, 4);
  F32(ply, 1), F32(ply, 2), F32(ply, 3);
  EXPECT_THAT(ReadError(Write("list.ply", ply)),
              AllOf(HasSubstr("list.ply: byte offset"), HasSubstr("list 'n' of 4294967295 items")));
  std::string ply64 =
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uint8 double i\n"
      "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  ply64 += '\xff';
  EXPECT_THAT(ReadError(Write("list64.ply", ply64)), HasSubstr("truncated binary data"));
}

// A binary header may declare as many points as the data has bytes (binary_compressed 88
// times more): the points' memory is checked against the limit before they are allocated.
// Here under a limit of 1 MB: 100,000 points of 3 bytes take 3.2 MB as rover::Points.
TEST_F(PointCloudTest, DeclaredPointsBeyondTheMemoryLimitAreAnErrorBeforeAllocating) {
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 1 1 1\nTYPE I I I\nWIDTH 100000\nDATA binary\n";
  pcd.append(300000, '\1');
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 100000\nproperty char x\n"
      "property char y\nproperty char z\nend_header\n";
  ply.append(300000, '\1');
  const fs::path pcd_file = Write("many.pcd", pcd), ply_file = Write("many.ply", ply);
  const int64_t limit = InputMemoryLimit();
  SetInputMemoryLimit(int64_t{1} << 20);
  const std::string pcd_error = ReadError(pcd_file), ply_error = ReadError(ply_file);
  SetInputMemoryLimit(limit);
  for (const std::string& e : {pcd_error, ply_error}) {
    EXPECT_THAT(e, AllOf(HasSubstr("100000 points would take about 4 MB of memory"),
                         HasSubstr("more than the 1 MB one input may take")));
  }
  EXPECT_THAT(pcd_error, HasSubstr("many.pcd: "));
  EXPECT_EQ(ReadPointCloud(pcd_file).points.size(), 100000u);  // under the default limit
}

// FLT_MAX ("no return") and 1e30 (a shifted byte) are finite: every reader keeps them as they
// are, for the maps to drop and count (MapCommandTest.HugeCoordinatesFromEveryReaderAre...);
// a reader from memory gives what the same file gives.
TEST_F(PointCloudTest, HugeFiniteCoordinatesAreKeptExactlyAndNonFiniteOnesDropped) {
  const float flt_max = std::numeric_limits<float>::max();
  std::string pcd =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nDATA binary\n";
  for (const float v : {1.0f, flt_max, 1e30f}) F32(pcd, v), F32(pcd, 0), F32(pcd, -v);
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\n"
      "property double y\nproperty double z\nend_header\n";
  for (const double v : {1.7976931348623157e308, std::nan("")}) F64(ply, 0), F64(ply, v), F64(ply, 2);
  for (const auto& [name, bytes] : {std::pair<std::string, std::string>{"huge.pcd", pcd},
                                    {"huge.ply", ply}}) {
    const PointCloud file = ReadPointCloud(Write(name, bytes));
    const PointCloud memory = ParsePointCloud(bytes, name);
    ASSERT_EQ(file.points.size(), memory.points.size()) << name;
    for (size_t k = 0; k < file.points.size(); ++k) {
      EXPECT_EQ(file.points[k].x, memory.points[k].x) << name;
      EXPECT_EQ(file.points[k].y, memory.points[k].y) << name;
      EXPECT_EQ(file.points[k].z, memory.points[k].z) << name;
    }
  }
  const PointCloud cloud = ReadPointCloud(Write("huge.pcd", pcd));
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[1].x, static_cast<double>(flt_max));
  EXPECT_EQ(cloud.points[2].z, -static_cast<double>(1e30f));
  const PointCloud ply_cloud = ReadPointCloud(Write("huge.ply", ply));
  EXPECT_EQ(ply_cloud.points.size(), 1u);
  EXPECT_EQ(ply_cloud.stats.dropped_nonfinite, 1);
  EXPECT_THAT(ReadError(Write("empty.xyz", "")), HasSubstr("empty.xyz: file is empty"));
  try {
    ParsePointCloud("", "empty.xyz");
    ADD_FAILURE() << "no InputError for empty bytes";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("empty.xyz: file is empty"));
  }
}

}  // namespace
}  // namespace rover::bench
