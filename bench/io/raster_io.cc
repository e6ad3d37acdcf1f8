#include "rover/bench/io/raster_io.h"

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <csetjmp>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <png.h>
#include <tiffio.h>

#include "rover/bench/common/atomic_file.h"
#include "rover/bench/common/input_error.h"
#include "rover/core/number_text.h"
#include "rover/scenarios/memory_limit.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

constexpr char kDemExpected[] = "expected a 16-bit single-channel PNG or a 32-bit float TIFF";
constexpr char kGeoTiffExpected[] = "expected a single-band 32-bit float GeoTIFF";

// The largest image read, in pixels (OpenCV's own default limit): a corrupt header cannot
// make the readers allocate without bound.
constexpr uint64_t kMaxPixels = uint64_t{1} << 30;

// GeoTIFF tags (GeoTIFF 1.1, OGC 19-008) and keys used here.
constexpr uint32_t kModelPixelScaleTag = 33550;
constexpr uint32_t kModelTiepointTag = 33922;
constexpr uint32_t kModelTransformationTag = 34264;
constexpr uint32_t kGeoKeyDirectoryTag = 34735;
constexpr uint32_t kGeoDoubleParamsTag = 34736;
constexpr uint32_t kGeoAsciiParamsTag = 34737;
constexpr uint16_t kGtModelTypeGeoKey = 1024;
constexpr uint16_t kGtRasterTypeGeoKey = 1025;
constexpr uint16_t kGtCitationGeoKey = 1026;
constexpr uint16_t kProjectedCsTypeGeoKey = 3072;
constexpr uint16_t kProjLinearUnitsGeoKey = 3076;
constexpr uint16_t kModelTypeProjected = 1;
constexpr uint16_t kRasterPixelIsArea = 1;
constexpr uint16_t kRasterPixelIsPoint = 2;
constexpr uint16_t kUserDefined = 32767;
constexpr uint16_t kLinearMeter = 9001;
constexpr char kCitation[] = "rover-bench local frame (x east, y north, metres)|";

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

// ---- libtiff plumbing ---------------------------------------------------------------------

// The GeoTIFF tags (and GDAL's no-data tag), registered with libtiff through its tag extender so
// that they are read and written like known tags (the way libgeotiff's xtiff.c does it).
TIFFExtendProc parent_extender = nullptr;

void GeoTiffTagExtender(TIFF* tif) {
  static const TIFFFieldInfo kFields[] = {
      {kModelPixelScaleTag, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("ModelPixelScaleTag")},
      {kModelTiepointTag, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("ModelTiepointTag")},
      {kModelTransformationTag, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("ModelTransformationTag")},
      {kGeoKeyDirectoryTag, -1, -1, TIFF_SHORT, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("GeoKeyDirectoryTag")},
      {kGeoDoubleParamsTag, -1, -1, TIFF_DOUBLE, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("GeoDoubleParamsTag")},
      {kGeoAsciiParamsTag, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0,
       const_cast<char*>("GeoAsciiParamsTag")},
      // GDAL's no-data tag; libtiff 4.5.0 does not know it yet (a libtiff that does keeps its
      // own definition: already known tags are not merged again).
      {TIFFTAG_GDAL_NODATA, -1, -1, TIFF_ASCII, FIELD_CUSTOM, 1, 0,
       const_cast<char*>("GDALNoDataValue")},
  };
  TIFFMergeFieldInfo(tif, kFields, sizeof(kFields) / sizeof(kFields[0]));
  if (parent_extender != nullptr) parent_extender(tif);
}

void RegisterGeoTiffTags() {
  static std::once_flag once;
  std::call_once(once, [] { parent_extender = TIFFSetTagExtender(GeoTiffTagExtender); });
}

// Collects libtiff's error messages of one handle, instead of printing them.
int CollectTiffError(TIFF* /*tif*/, void* user_data, const char* module, const char* fmt,
                     va_list ap) {
  char message[512];
  std::vsnprintf(message, sizeof(message), fmt, ap);
  auto* errors = static_cast<std::string*>(user_data);
  if (!errors->empty()) errors->append("; ");
  if (module != nullptr && module[0] != '\0') errors->append(module).append(": ");
  errors->append(message);
  return 1;  // handled: libtiff's global handler does not print it
}

// Drops libtiff's warnings (unknown private tags and the like), which are no reason to fail.
int IgnoreTiffWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

struct TiffCloser {
  void operator()(TIFF* tif) const { TIFFClose(tif); }
};
using TiffHandle = std::unique_ptr<TIFF, TiffCloser>;

// Opens `path` with the GeoTIFF tags registered; libtiff's errors go to `*errors`, which must
// outlive the handle.
TiffHandle OpenTiff(const fs::path& path, const char* mode, std::string* errors) {
  RegisterGeoTiffTags();
  TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetErrorHandlerExtR(options, CollectTiffError, errors);
  TIFFOpenOptionsSetWarningHandlerExtR(options, IgnoreTiffWarning, nullptr);
  TIFF* tif = TIFFOpenExt(path.c_str(), mode, options);
  TIFFOpenOptionsFree(options);
  return TiffHandle(tif);
}

// ---- reading ------------------------------------------------------------------------------

enum class FileKind { kPng, kTiff, kOther };

// The first bytes of `path`; InputError when it is missing, not a regular file or unreadable.
std::string ReadHead(const fs::path& path, size_t n) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) Fail(path, "no such file");
  if (fs::is_directory(status)) Fail(path, "is a directory, expected an image file");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, std::string("cannot open for reading: ") + std::strerror(errno));
  std::string head(n, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n));
  if (in.bad()) Fail(path, "read error");
  head.resize(static_cast<size_t>(in.gcount()));
  if (head.empty()) Fail(path, "empty file, expected an image");
  return head;
}

FileKind KindOf(const std::string& head) {
  static constexpr char kPngSignature[] = "\x89PNG\r\n\x1a\n";
  if (head.compare(0, 8, kPngSignature, 8) == 0) return FileKind::kPng;
  if (head.size() >= 4 &&
      ((head[0] == 'I' && head[1] == 'I' && head[3] == 0 && (head[2] == 42 || head[2] == 43)) ||
       (head[0] == 'M' && head[1] == 'M' && head[2] == 0 && (head[3] == 42 || head[3] == 43)))) {
    return FileKind::kTiff;
  }
  return FileKind::kOther;
}

uint32_t BigEndian32(const std::string& s, size_t at) {
  return (static_cast<uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

// `bytes_per_pixel`: what reading the image and using it will hold per pixel, for the memory
// estimate.
void CheckSize(const fs::path& path, uint64_t width, uint64_t height, double bytes_per_pixel) {
  if (width == 0 || height == 0) {
    Fail(path, "empty image (" + std::to_string(width) + " x " + std::to_string(height) +
                   " pixels), expected at least one pixel");
  }
  if (width * height > kMaxPixels) {
    Fail(path, "image of " + std::to_string(width) + " x " + std::to_string(height) +
                   " pixels, expected at most " + std::to_string(kMaxPixels) + " pixels");
  }
  CheckInputMemory(path.string(),
                   "an image of " + std::to_string(width) + " x " + std::to_string(height) +
                       " pixels",
                   static_cast<double>(width * height) * bytes_per_pixel);
}

// libpng reports an error by calling this, which must not return: the message is kept and
// control goes back to the setjmp of DecodeGrey16.
[[noreturn]] void PngError(png_structp png, png_const_charp message) {
  auto* error = static_cast<std::string*>(png_get_error_ptr(png));
  if (error->empty()) *error = message;
  std::longjmp(png_jmpbuf(png), 1);
}

void PngWarning(png_structp, png_const_charp) {}  // a warning is no reason to fail

// Decodes a 16-bit grey PNG of width x height pixels (already checked from its header) into
// `pixels` (width * height values, host byte order) through `rows` (height pointers). False,
// with libpng's message in *error, on any libpng error. libpng longjmps into this function on
// an error: nothing here has a destructor, and the buffers are the caller's.
bool DecodeGrey16(std::FILE* file, uint32_t width, uint32_t height, uint16_t* pixels,
                  png_bytep* rows, std::string* error) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, error, PngError, PngWarning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    *error = "libpng could not start";
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, file);
  png_set_user_limits(png, 0x7fffffff, 0x7fffffff);
  png_read_info(png, info);
  if (png_get_image_width(png, info) != width || png_get_image_height(png, info) != height ||
      png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY) {
    *error = "the image header read by libpng differs from the file's first IHDR";
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  if (std::endian::native == std::endian::little) png_set_swap(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  for (uint32_t r = 0; r < height; ++r) {
    rows[r] = reinterpret_cast<png_bytep>(pixels + static_cast<size_t>(r) * width);
  }
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

// A 16-bit grey PNG: the header is checked here (so the message can say what the file holds),
// the pixels are decoded by libpng, whose messages become the InputError's.
RasterValues ReadPngDem(const fs::path& path, const std::string& head, double z_scale,
                        double z_offset, double extra_bytes_per_pixel) {
  // Signature (8), IHDR length (4), "IHDR" (4), width (4), height (4), depth (1), colour (1).
  if (head.size() < 26 || head.compare(12, 4, "IHDR") != 0) {
    Fail(path, "corrupt PNG: no image header (IHDR)");
  }
  const uint32_t width = BigEndian32(head, 16);
  const uint32_t height = BigEndian32(head, 20);
  const int depth = static_cast<unsigned char>(head[24]);
  const int colour_type = static_cast<unsigned char>(head[25]);
  std::string found;
  switch (colour_type) {
    case 0:
      found = "1-channel";
      break;
    case 2:
      found = "3-channel";
      break;
    case 3:
      found = "palette (3-channel)";
      break;
    case 4:
      found = "2-channel (grey + alpha)";
      break;
    case 6:
      found = "4-channel";
      break;
    default:
      Fail(path, "corrupt PNG: colour type " + std::to_string(colour_type));
  }
  if (depth != 16 || colour_type != 0) {
    Fail(path,
         std::string(kDemExpected) + ", found " + std::to_string(depth) + "-bit " + found + " PNG");
  }
  // The decoded 16-bit pixels, a row pointer each row and the float heights.
  CheckSize(path, width, height, 2 + 4 + extra_bytes_per_pixel + 8.0 / width);

  std::vector<uint16_t> pixels(static_cast<size_t>(width) * height);
  std::vector<png_bytep> rows(height);
  std::string error;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) Fail(path, std::string("cannot open for reading: ") + std::strerror(errno));
  const bool decoded = DecodeGrey16(file, width, height, pixels.data(), rows.data(), &error);
  std::fclose(file);
  if (!decoded) Fail(path, "corrupt or truncated PNG: " + error);
  RasterValues heights(height, width);
  for (uint32_t r = 0; r < height; ++r) {
    const uint16_t* row = pixels.data() + static_cast<size_t>(r) * width;
    for (uint32_t c = 0; c < width; ++c) {
      heights(r, c) = static_cast<float>(static_cast<double>(row[c]) * z_scale + z_offset);
    }
  }
  return heights;
}

// What one TIFF directory holds, as far as these readers care.
struct TiffLayout {
  uint32_t width = 0;
  uint32_t height = 0;
  uint16_t bits = 0;
  uint16_t format = SAMPLEFORMAT_UINT;
  uint16_t channels = 1;
  bool has_nodata = false;
  double nodata = 0.0;  // meaningful when has_nodata (may be NaN)
};

std::string DescribeTiffPixels(const TiffLayout& layout) {
  std::string format;
  switch (layout.format) {
    case SAMPLEFORMAT_UINT:
      format = "unsigned integer";
      break;
    case SAMPLEFORMAT_INT:
      format = "signed integer";
      break;
    case SAMPLEFORMAT_IEEEFP:
      format = "float";
      break;
    default:
      format = "sample format " + std::to_string(layout.format);
      break;
  }
  return std::to_string(layout.bits) + "-bit " + format + " " + std::to_string(layout.channels) +
         "-channel TIFF";
}

TiffLayout ReadTiffLayout(TIFF* tif, const fs::path& path, const std::string& errors) {
  TiffLayout layout;
  if (TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &layout.width) != 1 ||
      TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &layout.height) != 1) {
    Fail(path, "corrupt TIFF: no image size" + (errors.empty() ? "" : " (" + errors + ")"));
  }
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &layout.bits);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &layout.format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &layout.channels);
  const char* nodata = nullptr;
  if (TIFFGetField(tif, TIFFTAG_GDAL_NODATA, &nodata) == 1 && nodata != nullptr) {
    const std::string text(nodata);
    if (text.find_first_not_of(" \t") != std::string::npos) {
      char* end = nullptr;
      layout.nodata = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || std::string(end).find_first_not_of(" \t") != std::string::npos) {
        Fail(path, "expected a number in the GDAL_NODATA tag, found \"" + text + "\"");
      }
      layout.has_nodata = true;
    }
  }
  return layout;
}

// Reads the samples of the single band of the current directory, stripped or tiled, as T,
// and stores convert(sample) at each pixel of `out` (already sized height x width).
template <typename T, typename Convert>
void ReadSamples(TIFF* tif, const fs::path& path, const TiffLayout& layout,
                 const std::string& errors, Convert convert, RasterValues* out) {
  auto fail_read = [&](const std::string& where) {
    Fail(path, "corrupt or truncated TIFF: cannot read " + where +
                   (errors.empty() ? "" : " (" + errors + ")"));
  };
  if (TIFFIsTiled(tif)) {
    uint32_t tile_width = 0;
    uint32_t tile_height = 0;
    TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tile_width);
    TIFFGetField(tif, TIFFTAG_TILELENGTH, &tile_height);
    const tmsize_t tile_bytes = TIFFTileSize(tif);
    if (tile_width == 0 || tile_height == 0 ||
        tile_bytes < static_cast<tmsize_t>(sizeof(T)) * tile_width * tile_height) {
      fail_read("the tile layout");
    }
    // The tile buffer is declared apart from the image: a 3 x 2 image may declare 65535 x 4096
    // tiles of doubles (2 GB).
    CheckInputMemory(path.string(),
                     "tiles of " + std::to_string(tile_width) + " x " +
                         std::to_string(tile_height) + " pixels",
                     static_cast<double>(tile_bytes));
    std::vector<T> tile(static_cast<size_t>(tile_bytes) / sizeof(T) + 1);
    for (uint32_t y0 = 0; y0 < layout.height; y0 += tile_height) {
      for (uint32_t x0 = 0; x0 < layout.width; x0 += tile_width) {
        if (TIFFReadTile(tif, tile.data(), x0, y0, 0, 0) < 0) {
          fail_read("the tile at pixel (" + std::to_string(x0) + ", " + std::to_string(y0) + ")");
        }
        const uint32_t y1 = std::min(layout.height, y0 + tile_height);
        const uint32_t x1 = std::min(layout.width, x0 + tile_width);
        for (uint32_t y = y0; y < y1; ++y) {
          const T* row = tile.data() + static_cast<size_t>(y - y0) * tile_width;
          for (uint32_t x = x0; x < x1; ++x) (*out)(y, x) = convert(row[x - x0]);
        }
      }
    }
  } else {
    const tmsize_t line_bytes = TIFFScanlineSize(tif);
    if (line_bytes < static_cast<tmsize_t>(sizeof(T)) * layout.width) fail_read("the strips");
    std::vector<T> line(static_cast<size_t>(line_bytes) / sizeof(T) + 1);
    for (uint32_t y = 0; y < layout.height; ++y) {
      if (TIFFReadScanline(tif, line.data(), y, 0) < 0) fail_read("row " + std::to_string(y));
      for (uint32_t x = 0; x < layout.width; ++x) (*out)(y, x) = convert(line[x]);
    }
  }
  if (!errors.empty()) Fail(path, "corrupt TIFF: " + errors);
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A DEM TIFF: 16-bit integers scaled to metres, or floats in metres.
RasterValues ReadTiffDem(const fs::path& path, double z_scale, double z_offset,
                         double extra_bytes_per_pixel) {
  std::string errors;
  TiffHandle tif = OpenTiff(path, "r", &errors);
  if (tif == nullptr) Fail(path, "corrupt TIFF: " + errors);
  const TiffLayout layout = ReadTiffLayout(tif.get(), path, errors);
  const bool is_int16 = layout.bits == 16 &&
                        (layout.format == SAMPLEFORMAT_UINT || layout.format == SAMPLEFORMAT_INT);
  const bool is_float =
      layout.format == SAMPLEFORMAT_IEEEFP && (layout.bits == 32 || layout.bits == 64);
  if (layout.channels != 1 || (!is_int16 && !is_float)) {
    Fail(path, std::string(kDemExpected) + ", found " + DescribeTiffPixels(layout));
  }
  // The float heights, and a row or tile of samples.
  CheckSize(path, layout.width, layout.height, 4 + 8 + extra_bytes_per_pixel);
  RasterValues heights(layout.height, layout.width);
  const bool nodata = layout.has_nodata && !std::isnan(layout.nodata);
  auto scaled = [&](auto v) {
    if (nodata && static_cast<double>(v) == layout.nodata) return kNaN;
    return static_cast<float>(static_cast<double>(v) * z_scale + z_offset);
  };
  auto metres = [&](auto v) {
    if (nodata && static_cast<double>(v) == layout.nodata) return kNaN;
    return static_cast<float>(v);
  };
  if (layout.bits == 16 && layout.format == SAMPLEFORMAT_UINT) {
    ReadSamples<uint16_t>(tif.get(), path, layout, errors, scaled, &heights);
  } else if (layout.bits == 16) {
    ReadSamples<int16_t>(tif.get(), path, layout, errors, scaled, &heights);
  } else if (layout.bits == 32) {
    ReadSamples<float>(tif.get(), path, layout, errors, metres, &heights);
  } else {
    ReadSamples<double>(tif.get(), path, layout, errors, metres, &heights);
  }
  for (Eigen::Index r = 0; r < heights.rows(); ++r) {
    for (Eigen::Index c = 0; c < heights.cols(); ++c) {
      if (std::isinf(heights(r, c))) {
        Fail(path, "expected finite heights or NaN (no data), found " +
                       std::to_string(heights(r, c)) + " at row " + std::to_string(r) +
                       ", column " + std::to_string(c));
      }
    }
  }
  return heights;
}

// The array of a pass-count GeoTIFF tag, empty when the tag is absent.
template <typename T>
std::vector<T> GetArrayTag(TIFF* tif, uint32_t tag) {
  uint16_t count = 0;
  T* data = nullptr;
  if (TIFFGetField(tif, tag, &count, &data) != 1 || data == nullptr) return {};
  return std::vector<T>(data, data + count);
}

// The value of a SHORT GeoKey stored in the directory itself, or `fallback`.
uint16_t GeoKeyShort(const std::vector<uint16_t>& directory, uint16_t key, uint16_t fallback) {
  if (directory.size() < 4) return fallback;
  const size_t keys = directory[3];
  for (size_t k = 0; k < keys && 4 * (k + 2) <= directory.size(); ++k) {
    const uint16_t* entry = &directory[4 * (k + 1)];
    if (entry[0] == key && entry[1] == 0) return entry[3];
  }
  return fallback;
}

// The cell index k with k * cell_size = coordinate, which must be (close to) an integer.
int64_t GridIndexOf(const fs::path& path, const char* what, double coordinate, double cell_size) {
  const double k = coordinate / cell_size;
  if (!std::isfinite(k) || std::abs(k) > 1e15 || std::abs(k - std::round(k)) > 1e-6) {
    Fail(path, std::string("expected the raster's ") + what + " on the grid of cell size " +
                   ReadableText(cell_size) + " m (a multiple of it), found " +
                   ReadableText(coordinate) + " m");
  }
  return static_cast<int64_t>(std::llround(k));
}

// ---- writing ------------------------------------------------------------------------------

// Sets the tags and writes the pixels; false on any libtiff failure.
bool WriteGeoTiffContents(TIFF* tif, const Raster& raster, const std::string& description) {
  const auto width = static_cast<uint32_t>(raster.cols());
  const auto height = static_cast<uint32_t>(raster.rows());
  const uint32_t rows_per_strip =
      std::max<uint32_t>(1, static_cast<uint32_t>((uint64_t{1} << 16) / (uint64_t{4} * width)));
  const bool deflate = TIFFIsCODECConfigured(COMPRESSION_ADOBE_DEFLATE) != 0;
  bool ok = TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, width) == 1 &&
            TIFFSetField(tif, TIFFTAG_IMAGELENGTH, height) == 1 &&
            TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 32) == 1 &&
            TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP) == 1 &&
            TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1) == 1 &&
            TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK) == 1 &&
            TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG) == 1 &&
            TIFFSetField(tif, TIFFTAG_ORIENTATION, ORIENTATION_TOPLEFT) == 1 &&
            TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, rows_per_strip) == 1 &&
            TIFFSetField(tif, TIFFTAG_COMPRESSION,
                         deflate ? COMPRESSION_ADOBE_DEFLATE : COMPRESSION_NONE) == 1;
  if (ok && deflate) ok = TIFFSetField(tif, TIFFTAG_PREDICTOR, PREDICTOR_FLOATINGPOINT) == 1;
  ok = ok && TIFFSetField(tif, TIFFTAG_IMAGEDESCRIPTION, description.c_str()) == 1 &&
       TIFFSetField(tif, TIFFTAG_SOFTWARE, "rover-bench") == 1 &&
       TIFFSetField(tif, TIFFTAG_GDAL_NODATA, "nan") == 1;

  const double scale[3] = {raster.cell_size, raster.cell_size, 0.0};
  const double top_y = raster.origin_y() + static_cast<double>(raster.rows()) * raster.cell_size;
  const double tiepoint[6] = {0.0, 0.0, 0.0, raster.origin_x(), top_y, 0.0};
  // Header (version 1, revision 1.0, key count), then (key, location, count, value) sorted by
  // key; location 0 = the value is in the entry, kGeoAsciiParamsTag = offset into that string.
  const uint16_t citation_length = sizeof(kCitation) - 1;
  // clang-format off
  const uint16_t geo_keys[] = {
      1, 1, 0, 5,
      kGtModelTypeGeoKey, 0, 1, kModelTypeProjected,
      kGtRasterTypeGeoKey, 0, 1, kRasterPixelIsArea,
      kGtCitationGeoKey, static_cast<uint16_t>(kGeoAsciiParamsTag), citation_length, 0,
      kProjectedCsTypeGeoKey, 0, 1, kUserDefined,
      kProjLinearUnitsGeoKey, 0, 1, kLinearMeter,
  };
  // clang-format on
  ok = ok && TIFFSetField(tif, kModelPixelScaleTag, 3, scale) == 1 &&
       TIFFSetField(tif, kModelTiepointTag, 6, tiepoint) == 1 &&
       TIFFSetField(tif, kGeoKeyDirectoryTag, static_cast<int>(std::size(geo_keys)), geo_keys) ==
           1 &&
       TIFFSetField(tif, kGeoAsciiParamsTag, kCitation) == 1;

  // The encoder (the predictor) works in place, so each row goes through a scratch copy.
  std::vector<float> line(width);
  for (uint32_t r = 0; ok && r < height; ++r) {
    const float* row = raster.values.data() + static_cast<size_t>(r) * width;
    std::copy(row, row + width, line.data());
    ok = TIFFWriteScanline(tif, line.data(), r, 0) == 1;
  }
  return ok && TIFFWriteDirectory(tif) == 1;
}

}  // namespace

RasterValues ReadDem(const fs::path& path, double z_scale, double z_offset,
                     double extra_bytes_per_pixel) {
  if (!std::isfinite(z_scale) || z_scale == 0.0 || !std::isfinite(z_offset)) {
    Fail(path, "expected a finite non-zero z scale and a finite z offset, found scale " +
                   ReadableText(z_scale) + ", offset " + ReadableText(z_offset));
  }
  const std::string head = ReadHead(path, 64);
  switch (KindOf(head)) {
    case FileKind::kPng:
      return ReadPngDem(path, head, z_scale, z_offset, extra_bytes_per_pixel);
    case FileKind::kTiff:
      return ReadTiffDem(path, z_scale, z_offset, extra_bytes_per_pixel);
    case FileKind::kOther:
      break;
  }
  Fail(path, std::string(kDemExpected) + ", found a file that is neither PNG nor TIFF");
}

void WriteGeoTiff(const fs::path& path, const Raster& raster, const std::string& description) {
  if (raster.box.empty()) throw std::invalid_argument("WriteGeoTiff: empty raster");
  if (!(raster.cell_size > 0.0) || !std::isfinite(raster.cell_size)) {
    throw std::invalid_argument("WriteGeoTiff: cell size " + ReadableText(raster.cell_size) +
                                " is not positive and finite");
  }
  if (raster.values.rows() != raster.rows() || raster.values.cols() != raster.cols()) {
    throw std::invalid_argument("WriteGeoTiff: values are " + std::to_string(raster.values.rows()) +
                                " x " + std::to_string(raster.values.cols()) + ", the box is " +
                                std::to_string(raster.rows()) + " x " +
                                std::to_string(raster.cols()));
  }
  if (raster.cols() > int64_t{1} << 30 || raster.rows() > int64_t{1} << 30) {
    throw std::invalid_argument("WriteGeoTiff: raster too large for one TIFF");
  }
  // Classic TIFF addresses 4 GiB; above ~3.5 GiB of pixels, write BigTIFF.
  const uint64_t bytes = static_cast<uint64_t>(raster.values.size()) * sizeof(float);
  const char* mode = bytes > (uint64_t{7} << 29) ? "w8" : "w";

  WriteFileAtomically(path, [&](const fs::path& temporary) {
    std::string errors;
    bool ok = false;
    {
      TiffHandle tif = OpenTiff(temporary, mode, &errors);
      if (tif != nullptr) {
        ok = WriteGeoTiffContents(tif.get(), raster, description) && TIFFFlush(tif.get()) == 1;
      }
    }  // closed here
    if (!ok || !errors.empty()) {
      throw std::runtime_error("cannot write GeoTIFF " + path.string() + ": " +
                               (errors.empty() ? "libtiff failed" : errors));
    }
  });
}

Raster ReadGeoTiff(const fs::path& path) {
  const std::string head = ReadHead(path, 8);
  if (KindOf(head) != FileKind::kTiff) {
    Fail(path, std::string(kGeoTiffExpected) + ", found a file that is not a TIFF");
  }
  std::string errors;
  TiffHandle tif = OpenTiff(path, "r", &errors);
  if (tif == nullptr) Fail(path, "corrupt TIFF: " + errors);
  const TiffLayout layout = ReadTiffLayout(tif.get(), path, errors);
  if (layout.channels != 1 || layout.bits != 32 || layout.format != SAMPLEFORMAT_IEEEFP) {
    Fail(path, std::string(kGeoTiffExpected) + ", found " + DescribeTiffPixels(layout));
  }
  CheckSize(path, layout.width, layout.height, 4 + 8);

  const std::vector<double> scale = GetArrayTag<double>(tif.get(), kModelPixelScaleTag);
  const std::vector<double> tiepoint = GetArrayTag<double>(tif.get(), kModelTiepointTag);
  if (scale.size() < 2 || tiepoint.size() < 6) {
    Fail(path, std::string(kGeoTiffExpected) +
                   " with ModelPixelScaleTag (33550) and ModelTiepointTag (33922), found " +
                   (scale.size() < 2 ? "no pixel scale" : "no tie point"));
  }
  const double cell_size = scale[0];
  if (!(cell_size > 0.0) || !std::isfinite(cell_size) ||
      std::abs(scale[1] - cell_size) > 1e-9 * cell_size) {
    Fail(path, "expected square pixels of a positive size, found pixel scale " +
                   ReadableText(scale[0]) + " x " + ReadableText(scale[1]));
  }
  const std::vector<uint16_t> geo_keys = GetArrayTag<uint16_t>(tif.get(), kGeoKeyDirectoryTag);
  // A PixelIsPoint tie point refers to the pixel's centre, a PixelIsArea one to its corner.
  const double shift =
      GeoKeyShort(geo_keys, kGtRasterTypeGeoKey, kRasterPixelIsArea) == kRasterPixelIsPoint ? 0.5
                                                                                            : 0.0;
  const double origin_x = tiepoint[3] - (tiepoint[0] + shift) * cell_size;
  const double top_y = tiepoint[4] + (tiepoint[1] + shift) * cell_size;
  const double origin_y = top_y - static_cast<double>(layout.height) * cell_size;

  Raster raster;
  raster.cell_size = cell_size;
  raster.box.i_min = GridIndexOf(path, "west edge x", origin_x, cell_size);
  raster.box.j_min = GridIndexOf(path, "south edge y", origin_y, cell_size);
  raster.box.i_max = raster.box.i_min + layout.width;
  raster.box.j_max = raster.box.j_min + layout.height;
  raster.values.resize(layout.height, layout.width);
  const bool nodata = layout.has_nodata && !std::isnan(layout.nodata);
  ReadSamples<float>(
      tif.get(), path, layout, errors,
      [&](float v) { return nodata && static_cast<double>(v) == layout.nodata ? kNaN : v; },
      &raster.values);
  return raster;
}

}  // namespace rover::bench
