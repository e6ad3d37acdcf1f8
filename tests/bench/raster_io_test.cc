#include "rover/bench/io/raster_io.h"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
// OpenCV before libtiff (see bench/io/raster_io.cc).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
// clang-format off
#include <tiffio.h>
// clang-format on

#include "rover/bench/common/input_error.h"
#include "rover/core/raster.h"
#include "rover/testing/png_bytes.h"
#include "rover/scenarios/memory_limit.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Runs a shell command; returns its standard output and sets *status to its exit status.
std::string RunCommand(const std::string& command, int* status) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    *status = -1;
    return out;
  }
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  *status = pclose(pipe);
  return out;
}

std::string Quoted(const fs::path& path) { return "'" + path.string() + "'"; }

std::string Exact(double v) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.17g", v);
  return text;
}

// A float TIFF written with libtiff alone (no GeoTIFF tags, no code under test): `values`
// row-major, `tile` > 0 writes tiles of that side instead of strips.
template <typename T>
void WriteTiffWithLibtiff(const fs::path& path, int width, int height, int channels,
                          uint16_t sample_format, const std::vector<T>& values, int tile = 0) {
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(tif, nullptr);
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, width);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, height);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, static_cast<int>(8 * sizeof(T)));
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, sample_format);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, channels);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, channels == 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
  const size_t row_samples = static_cast<size_t>(width) * channels;
  if (tile > 0) {
    TIFFSetField(tif, TIFFTAG_TILEWIDTH, tile);
    TIFFSetField(tif, TIFFTAG_TILELENGTH, tile);
    std::vector<T> buffer(static_cast<size_t>(tile) * tile * channels);
    for (int y0 = 0; y0 < height; y0 += tile) {
      for (int x0 = 0; x0 < width; x0 += tile) {
        std::fill(buffer.begin(), buffer.end(), T{});
        for (int y = y0; y < std::min(height, y0 + tile); ++y) {
          for (int x = x0; x < std::min(width, x0 + tile); ++x) {
            for (int c = 0; c < channels; ++c) {
              buffer[(static_cast<size_t>(y - y0) * tile + (x - x0)) * channels + c] =
                  values[y * row_samples + static_cast<size_t>(x) * channels + c];
            }
          }
        }
        ASSERT_GE(TIFFWriteTile(tif, buffer.data(), x0, y0, 0, 0), 0);
      }
    }
  } else {
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, 2);
    std::vector<T> row(row_samples);
    for (int y = 0; y < height; ++y) {
      std::copy(values.begin() + y * row_samples, values.begin() + (y + 1) * row_samples,
                row.begin());
      ASSERT_EQ(TIFFWriteScanline(tif, row.data(), y, 0), 1);
    }
  }
  TIFFClose(tif);
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void Truncate(const fs::path& path, double fraction) {
  fs::resize_file(path,
                  static_cast<uintmax_t>(static_cast<double>(fs::file_size(path)) * fraction));
}

// Expects `call` to throw InputError whose message names `path` and contains `expected`.
void ExpectInputError(const std::function<void()>& call, const fs::path& path,
                      const std::string& expected) {
  try {
    call();
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path.string()));
    EXPECT_THAT(e.what(), HasSubstr(expected));
  }
}

// A raster with negative indices, a non-binary cell size, NaN holes and distinct values.
Raster TestRaster() {
  Raster r = Raster::Unknown({-37, 12, -37 + 23, 12 + 17}, 0.1);
  for (Eigen::Index row = 0; row < r.values.rows(); ++row) {
    for (Eigen::Index col = 0; col < r.values.cols(); ++col) {
      if ((row * 7 + col * 3) % 11 == 0) continue;  // NaN
      r.values(row, col) = static_cast<float>(std::sin(0.37 * row) * 3.0 + 0.001 * col);
    }
  }
  r.values(0, 1) = -0.0f;
  r.values(1, 0) = std::numeric_limits<float>::denorm_min();
  return r;
}

class RasterIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rover_raster_io_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// ---- ReadDem ------------------------------------------------------------------------------

TEST_F(RasterIoTest, Png16HeightsAreValueTimesScalePlusOffset) {
  cv::Mat image(3, 5, CV_16UC1);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 5; ++c) image.at<uint16_t>(r, c) = static_cast<uint16_t>(r * 1000 + c);
  }
  image.at<uint16_t>(2, 4) = 65535;
  const fs::path path = dir_ / "dem.png";
  ASSERT_TRUE(cv::imwrite(path.string(), image));
  const double scale = 0.01;
  const double offset = -12.5;
  const RasterValues heights = ReadDem(path, scale, offset);
  ASSERT_EQ(heights.rows(), 3);
  ASSERT_EQ(heights.cols(), 5);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 5; ++c) {
      EXPECT_EQ(heights(r, c), static_cast<float>(image.at<uint16_t>(r, c) * scale + offset))
          << r << "," << c;
    }
  }
  EXPECT_EQ(heights(2, 4), static_cast<float>(65535 * scale + offset));
}

TEST_F(RasterIoTest, Tiff16UnsignedAndSignedAreScaled) {
  const std::vector<uint16_t> unsigned_values = {0, 1, 2, 40000, 65535, 7};
  const fs::path unsigned_path = dir_ / "u16.tif";
  WriteTiffWithLibtiff(unsigned_path, 3, 2, 1, SAMPLEFORMAT_UINT, unsigned_values);
  const RasterValues u = ReadDem(unsigned_path, 0.5, 3.0);
  ASSERT_EQ(u.rows(), 2);
  ASSERT_EQ(u.cols(), 3);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(u(i / 3, i % 3), static_cast<float>(unsigned_values[i] * 0.5 + 3.0));
  }
  const std::vector<int16_t> signed_values = {-32768, -1, 0, 1, 32767, 100};
  const fs::path signed_path = dir_ / "s16.tif";
  WriteTiffWithLibtiff(signed_path, 2, 3, 1, SAMPLEFORMAT_INT, signed_values);
  const RasterValues s = ReadDem(signed_path, 0.25, 0.0);
  ASSERT_EQ(s.rows(), 3);
  ASSERT_EQ(s.cols(), 2);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(s(i / 2, i % 2), static_cast<float>(signed_values[i] * 0.25));
  }
}

TEST_F(RasterIoTest, FloatTiffIsMetresWithNaNKept) {
  const int width = 7;
  const int height = 5;
  std::vector<float> values(width * height);
  for (int i = 0; i < width * height; ++i) values[i] = i % 4 == 1 ? kNaN : -3.25f + 0.37f * i;
  const fs::path path = dir_ / "f32.tif";
  WriteTiffWithLibtiff(path, width, height, 1, SAMPLEFORMAT_IEEEFP, values);
  // The scale and offset apply to integer images only.
  const RasterValues heights = ReadDem(path, 1000.0, 55.0);
  ASSERT_EQ(heights.rows(), height);
  ASSERT_EQ(heights.cols(), width);
  for (int i = 0; i < width * height; ++i) {
    if (std::isnan(values[i])) {
      EXPECT_TRUE(std::isnan(heights(i / width, i % width))) << i;
    } else {
      EXPECT_EQ(heights(i / width, i % width), values[i]) << i;
    }
  }
}

TEST_F(RasterIoTest, TiledFloat64TiffIsRead) {
  const int width = 21;
  const int height = 18;  // two partial tiles of 16 on each side
  std::vector<double> values(width * height);
  for (int i = 0; i < width * height; ++i) values[i] = 100.0 + 0.5 * i;
  const fs::path path = dir_ / "f64_tiled.tif";
  WriteTiffWithLibtiff(path, width, height, 1, SAMPLEFORMAT_IEEEFP, values, /*tile=*/16);
  const RasterValues heights = ReadDem(path, 1.0, 0.0);
  ASSERT_EQ(heights.rows(), height);
  ASSERT_EQ(heights.cols(), width);
  for (int i = 0; i < width * height; ++i) {
    EXPECT_EQ(heights(i / width, i % width), static_cast<float>(values[i])) << i;
  }
}

// A tiny image may declare huge tiles (the fuzzer's 3 x 2 pixels in 65535 x 4096 tiles of
// doubles took 2 GB): the tile buffer is checked against the memory limit before allocating.
TEST_F(RasterIoTest, TilesLargerThanTheMemoryLimitAreRejectedBeforeAllocating) {
  const fs::path path = dir_ / "huge_tiles.tif";
  WriteTiffWithLibtiff(path, 3, 2, 1, SAMPLEFORMAT_IEEEFP, std::vector<double>(6, 1.0),
                       /*tile=*/512);  // 2 MB a tile
  EXPECT_EQ(ReadDem(path, 1.0, 0.0).cols(), 3);
  const int64_t limit = InputMemoryLimit();
  SetInputMemoryLimit(1 << 20);
  ExpectInputError([&] { ReadDem(path, 1.0, 0.0); }, path, "tiles of 512 x 512 pixels");
  SetInputMemoryLimit(limit);
}

TEST_F(RasterIoTest, GdalNoDataValueBecomesNaN) {
  std::vector<float> values = {1.0f, -9999.0f, 2.0f, 3.0f, -9999.0f, 4.0f};
  const fs::path plain = dir_ / "plain.tif";
  const fs::path with_nodata = dir_ / "nodata.tif";
  WriteTiffWithLibtiff(plain, 3, 2, 1, SAMPLEFORMAT_IEEEFP, values);
  int status = 0;
  RunCommand(
      "gdal_translate -q -a_nodata -9999 " + Quoted(plain) + " " + Quoted(with_nodata) + " 2>&1",
      &status);
  ASSERT_EQ(status, 0);
  const RasterValues heights = ReadDem(with_nodata, 1.0, 0.0);
  ASSERT_EQ(heights.size(), 6);
  for (int i = 0; i < 6; ++i) {
    if (values[i] == -9999.0f) {
      EXPECT_TRUE(std::isnan(heights(i / 3, i % 3))) << i;
    } else {
      EXPECT_EQ(heights(i / 3, i % 3), values[i]) << i;
    }
  }
  // Without the tag, -9999 is a height like any other.
  EXPECT_EQ(ReadDem(plain, 1.0, 0.0)(0, 1), -9999.0f);
}

TEST_F(RasterIoTest, MissingFileAndDirectoryAreInputErrors) {
  const fs::path missing = dir_ / "nope.png";
  ExpectInputError([&] { ReadDem(missing, 1.0, 0.0); }, missing, "no such file");
  ExpectInputError([&] { ReadDem(dir_, 1.0, 0.0); }, dir_, "directory");
  ExpectInputError([&] { ReadGeoTiff(missing); }, missing, "no such file");
}

TEST_F(RasterIoTest, EightBitColourPngIsRejectedWithWhatItIs) {
  const fs::path path = dir_ / "colour.png";
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(10, 20, 30))));
  ExpectInputError([&] { ReadDem(path, 1.0, 0.0); }, path,
                   "expected a DEM: one band of 16-bit integers, of floats, or of integers the "
                   "file gives a scale or a unit for, found 8-bit 3-channel PNG");
}

TEST_F(RasterIoTest, EightBitGreyAnd16BitColourPngAreRejected) {
  const fs::path grey = dir_ / "grey8.png";
  ASSERT_TRUE(cv::imwrite(grey.string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(10))));
  ExpectInputError([&] { ReadDem(grey, 1.0, 0.0); }, grey, "found 8-bit 1-channel");
  const fs::path colour = dir_ / "colour16.png";
  ASSERT_TRUE(cv::imwrite(colour.string(), cv::Mat(4, 4, CV_16UC3, cv::Scalar(1, 2, 3))));
  ExpectInputError([&] { ReadDem(colour, 1.0, 0.0); }, colour, "found 16-bit 3-channel");
  const fs::path rgba = dir_ / "rgba16.png";
  ASSERT_TRUE(cv::imwrite(rgba.string(), cv::Mat(4, 4, CV_16UC4, cv::Scalar(1, 2, 3, 4))));
  ExpectInputError([&] { ReadDem(rgba, 1.0, 0.0); }, rgba, "found 16-bit 4-channel");
}

TEST_F(RasterIoTest, TruncatedPngIsAnInputErrorNotACrash) {
  cv::Mat image(120, 90, CV_16UC1);
  cv::randu(image, 0, 65535);
  for (double fraction : {0.9, 0.5, 0.1}) {
    const fs::path path = dir_ / ("truncated_" + std::to_string(fraction) + ".png");
    ASSERT_TRUE(cv::imwrite(path.string(), image));
    Truncate(path, fraction);
    ExpectInputError([&] { ReadDem(path, 1.0, 0.0); }, path, "PNG");
  }
  // Cut inside the header.
  const fs::path header_only = dir_ / "header_only.png";
  ASSERT_TRUE(cv::imwrite(header_only.string(), image));
  fs::resize_file(header_only, 20);
  ExpectInputError([&] { ReadDem(header_only, 1.0, 0.0); }, header_only, "corrupt PNG");
}

TEST_F(RasterIoTest, EmptyAndNonImageFilesAreRejected) {
  const fs::path empty = dir_ / "empty.png";
  WriteBytes(empty, "");
  ExpectInputError([&] { ReadDem(empty, 1.0, 0.0); }, empty, "empty file");
  const fs::path text = dir_ / "dem.png";
  WriteBytes(text, "x,y,z\n1,2,3\n");
  ExpectInputError([&] { ReadDem(text, 1.0, 0.0); }, text, "expected a raster file GDAL reads");
  // A PNG header declaring a 0 x 5 16-bit grey image.
  std::string png("\x89PNG\r\n\x1a\n", 8);
  png += std::string("\0\0\0\x0d", 4) + "IHDR" + std::string("\0\0\0\0", 4) +
         std::string("\0\0\0\x05", 4) + std::string("\x10\0\0\0\0", 5) + std::string("\0\0\0\0", 4);
  rover::testing::FixChunkCrc(png, 8);  // libpng checks the header's CRC before its width
  const fs::path zero = dir_ / "zero_width.png";
  WriteBytes(zero, png);
  ExpectInputError([&] { ReadDem(zero, 1.0, 0.0); }, zero, "corrupt PNG: libpng: Invalid IHDR data");
}

TEST_F(RasterIoTest, WrongTiffPixelTypesAreRejected) {
  const fs::path bytes = dir_ / "u8.tif";
  WriteTiffWithLibtiff(bytes, 2, 2, 1, SAMPLEFORMAT_UINT, std::vector<uint8_t>(4, 1));
  ExpectInputError([&] { ReadDem(bytes, 1.0, 0.0); }, bytes,
                   "expected a DEM: one band of 16-bit integers, of floats, or of integers the "
                   "file gives a scale or a unit for, found 8-bit unsigned integer 1-channel TIFF");
  const fs::path ints = dir_ / "i32.tif";
  WriteTiffWithLibtiff(ints, 2, 2, 1, SAMPLEFORMAT_INT, std::vector<int32_t>(4, 1));
  ExpectInputError([&] { ReadDem(ints, 1.0, 0.0); }, ints, "found 32-bit signed integer");
  const fs::path rgb = dir_ / "rgb_float.tif";
  WriteTiffWithLibtiff(rgb, 2, 2, 3, SAMPLEFORMAT_IEEEFP, std::vector<float>(12, 1.0f));
  ExpectInputError([&] { ReadDem(rgb, 1.0, 0.0); }, rgb, "3-channel");
  ExpectInputError([&] { ReadGeoTiff(rgb); }, rgb, "expected a single-band 32-bit float GeoTIFF");
}

TEST_F(RasterIoTest, TruncatedTiffAndInfiniteHeightsAreRejected) {
  const int width = 64;
  const int height = 64;
  std::vector<float> values(width * height, 1.5f);
  const fs::path truncated = dir_ / "truncated.tif";
  WriteTiffWithLibtiff(truncated, width, height, 1, SAMPLEFORMAT_IEEEFP, values);
  Truncate(truncated, 0.5);
  ExpectInputError([&] { ReadDem(truncated, 1.0, 0.0); }, truncated, "TIFF");
  const fs::path header = dir_ / "header.tif";
  WriteTiffWithLibtiff(header, width, height, 1, SAMPLEFORMAT_IEEEFP, values);
  fs::resize_file(header, 6);
  ExpectInputError([&] { ReadDem(header, 1.0, 0.0); }, header, "corrupt TIFF");

  values[5 * width + 3] = std::numeric_limits<float>::infinity();
  const fs::path infinite = dir_ / "inf.tif";
  WriteTiffWithLibtiff(infinite, width, height, 1, SAMPLEFORMAT_IEEEFP, values);
  ExpectInputError([&] { ReadDem(infinite, 1.0, 0.0); }, infinite, "at row 5, column 3");
}

TEST_F(RasterIoTest, BadScaleIsAnInputError) {
  const fs::path path = dir_ / "dem.png";
  ASSERT_TRUE(cv::imwrite(path.string(), cv::Mat(2, 2, CV_16UC1, cv::Scalar(5))));
  ExpectInputError([&] { ReadDem(path, 0.0, 0.0); }, path, "z scale");
  ExpectInputError([&] { ReadDem(path, std::nan(""), 0.0); }, path, "z scale");
  ExpectInputError([&] { ReadDem(path, 1.0, INFINITY); }, path, "offset");
}

// ---- WriteGeoTiff / ReadGeoTiff -----------------------------------------------------------

TEST_F(RasterIoTest, GdalReadsTheGeoTiffGeoreferencing) {
  const Raster raster = TestRaster();
  const fs::path path = dir_ / "roughness.tif";
  WriteGeoTiff(path, raster, "roughness (Loh et al.), test");

  int status = 0;
  // gdalinfo -json reports PROJ's complaints about a local (engineering) frame on stderr.
  const std::string out = RunCommand("gdalinfo -json " + Quoted(path) + " 2>/dev/null", &status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json info = nlohmann::json::parse(out);
  // at() throws (a test failure) where a key is missing.
  EXPECT_EQ(info.at("size").at(0).get<int>(), raster.cols());
  EXPECT_EQ(info.at("size").at(1).get<int>(), raster.rows());
  const nlohmann::json& transform = info.at("geoTransform");
  ASSERT_EQ(transform.size(), 6u);
  const double top_y = raster.origin_y() + static_cast<double>(raster.rows()) * raster.cell_size;
  EXPECT_DOUBLE_EQ(transform.at(0).get<double>(), -37 * 0.1);
  EXPECT_DOUBLE_EQ(transform.at(0).get<double>(), raster.origin_x());
  EXPECT_DOUBLE_EQ(transform.at(3).get<double>(), top_y);
  EXPECT_NEAR(transform.at(3).get<double>(), (12 + 17) * 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(transform.at(1).get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(transform.at(5).get<double>(), -0.1);
  EXPECT_EQ(transform.at(2).get<double>(), 0.0);
  EXPECT_EQ(transform.at(4).get<double>(), 0.0);
  ASSERT_EQ(info.at("bands").size(), 1u);
  const nlohmann::json& band = info.at("bands").at(0);
  EXPECT_EQ(band.at("type"), "Float32");
  ASSERT_TRUE(band.contains("noDataValue")) << band.dump();
  EXPECT_EQ(band.at("noDataValue"), "NaN");
  const nlohmann::json& metadata = info.at("metadata").at("");
  EXPECT_EQ(metadata.value("TIFFTAG_IMAGEDESCRIPTION", ""), "roughness (Loh et al.), test");
  EXPECT_EQ(metadata.value("AREA_OR_POINT", ""), "Area");
  EXPECT_THAT(info.at("coordinateSystem").at("wkt").get<std::string>(), HasSubstr("metre"));

  // Pixel (column 5, row 3) holds values(3, 5); (0, 0) is NaN (no data).
  const std::string value =
      RunCommand("gdallocationinfo -valonly " + Quoted(path) + " 5 3 2>/dev/null", &status);
  ASSERT_EQ(status, 0);
  EXPECT_NEAR(std::stod(value), raster.values(3, 5), 1e-6);
  const std::string geo_value =
      RunCommand("gdallocationinfo -valonly -geoloc " + Quoted(path) + " " +
                     std::to_string(raster.origin_x() + 5.5 * 0.1) + " " +
                     std::to_string(top_y - 3.5 * 0.1) + " 2>/dev/null",
                 &status);
  ASSERT_EQ(status, 0);
  EXPECT_NEAR(std::stod(geo_value), raster.values(3, 5), 1e-6);
}

TEST_F(RasterIoTest, GeoTiffRoundTripIsBitForBit) {
  const Raster raster = TestRaster();
  const fs::path path = dir_ / "round_trip.tif";
  WriteGeoTiff(path, raster, "round trip");
  const Raster back = ReadGeoTiff(path);
  EXPECT_EQ(back.box, raster.box);
  EXPECT_EQ(back.cell_size, raster.cell_size);
  ASSERT_EQ(back.values.rows(), raster.values.rows());
  ASSERT_EQ(back.values.cols(), raster.values.cols());
  EXPECT_EQ(std::memcmp(back.values.data(), raster.values.data(),
                        sizeof(float) * static_cast<size_t>(raster.values.size())),
            0);
  int nan_count = 0;
  for (Eigen::Index i = 0; i < raster.values.size(); ++i) {
    nan_count += std::isnan(back.values.data()[i]) ? 1 : 0;
  }
  EXPECT_GT(nan_count, 0);
  // No temporary file left beside the target.
  int files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
}

TEST_F(RasterIoTest, GeoTiffRoundTripOfWideAndPositiveBoxes) {
  // More than one strip, cells of 2 m, box in positive indices.
  Raster raster = Raster::Unknown({1000, 250, 1000 + 3000, 250 + 40}, 2.0);
  for (Eigen::Index i = 0; i < raster.values.size(); ++i) {
    raster.values.data()[i] = static_cast<float>(i % 977) * 0.001f;
  }
  const fs::path path = dir_ / "wide.tif";
  WriteGeoTiff(path, raster, "");
  const Raster back = ReadGeoTiff(path);
  EXPECT_EQ(back.box, raster.box);
  EXPECT_EQ(back.cell_size, 2.0);
  EXPECT_TRUE(back.values == raster.values);
}

TEST_F(RasterIoTest, WriteGeoTiffOverwritesAndFailsCleanly) {
  const fs::path path = dir_ / "layer.tif";
  Raster first = Raster::Unknown({0, 0, 4, 4}, 1.0);
  first.values.setConstant(1.0f);
  WriteGeoTiff(path, first, "first");
  Raster second = Raster::Unknown({-2, -2, 3, 1}, 0.5);
  second.values.setConstant(2.0f);
  WriteGeoTiff(path, second, "second");
  const Raster back = ReadGeoTiff(path);
  EXPECT_EQ(back.box, second.box);
  EXPECT_TRUE(back.values == second.values);

  EXPECT_THROW(WriteGeoTiff(dir_ / "no_such_dir" / "x.tif", second, ""), std::runtime_error);
  EXPECT_THROW(WriteGeoTiff(dir_ / "empty.tif", Raster::Unknown({0, 0, 0, 3}, 1.0), ""),
               std::invalid_argument);
  EXPECT_THROW(WriteGeoTiff(dir_ / "bad_cell.tif", Raster::Unknown({0, 0, 2, 2}, 0.0), ""),
               std::invalid_argument);
  Raster mismatched = Raster::Unknown({0, 0, 2, 2}, 1.0);
  mismatched.values.resize(3, 2);
  EXPECT_THROW(WriteGeoTiff(dir_ / "mismatch.tif", mismatched, ""), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir_ / "empty.tif"));
}

TEST_F(RasterIoTest, ReadGeoTiffRejectsFilesWithoutGeoreferencing) {
  const fs::path path = dir_ / "plain.tif";
  WriteTiffWithLibtiff(path, 3, 3, 1, SAMPLEFORMAT_IEEEFP, std::vector<float>(9, 1.0f));
  ExpectInputError([&] { ReadGeoTiff(path); }, path, "found no georeferencing");
  const fs::path png = dir_ / "dem.png";
  ASSERT_TRUE(cv::imwrite(png.string(), cv::Mat(2, 2, CV_16UC1, cv::Scalar(5))));
  ExpectInputError([&] { ReadGeoTiff(png); }, png, "not a TIFF");
  const fs::path u16 = dir_ / "u16.tif";
  WriteTiffWithLibtiff(u16, 3, 3, 1, SAMPLEFORMAT_UINT, std::vector<uint16_t>(9, 1));
  ExpectInputError([&] { ReadGeoTiff(u16); }, u16, "found 16-bit unsigned integer");
}

TEST_F(RasterIoTest, ReadGeoTiffRejectsOffGridOriginAndTruncation) {
  const Raster raster = TestRaster();
  const fs::path path = dir_ / "layer.tif";
  WriteGeoTiff(path, raster, "");
  // Shift the origin by a third of a cell with GDAL.
  const fs::path shifted = dir_ / "shifted.tif";
  const double top_y = raster.origin_y() + static_cast<double>(raster.rows()) * raster.cell_size;
  int status = 0;
  const double west = raster.origin_x() + 0.1 / 3;
  RunCommand("gdal_translate -q -a_ullr " + Exact(west) + " " + Exact(top_y) + " " +
                 Exact(west + static_cast<double>(raster.cols()) * 0.1) + " " +
                 Exact(raster.origin_y()) + " " + Quoted(path) + " " + Quoted(shifted) + " 2>&1",
             &status);
  ASSERT_EQ(status, 0);
  ExpectInputError([&] { ReadGeoTiff(shifted); }, shifted, "on the grid");

  Truncate(path, 0.4);
  ExpectInputError([&] { ReadGeoTiff(path); }, path, "TIFF");
}

TEST_F(RasterIoTest, ReadDemReadsAGeoTiffAsHeights) {
  const Raster raster = TestRaster();
  const fs::path path = dir_ / "heights.tif";
  WriteGeoTiff(path, raster, "heights");
  const RasterValues heights = ReadDem(path, 1.0, 0.0);
  EXPECT_EQ(std::memcmp(heights.data(), raster.values.data(),
                        sizeof(float) * static_cast<size_t>(raster.values.size())),
            0);
}

}  // namespace
}  // namespace rover::bench
