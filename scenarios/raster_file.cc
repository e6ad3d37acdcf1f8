#include "rover/scenarios/raster_file.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <cpl_string.h>
#include <cpl_vsi.h>
#include <gdal.h>
#include <ogr_srs_api.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "rover/core/number_text.h"
#include "rover/scenarios/input_error.h"
#include "rover/scenarios/memory_limit.h"

namespace rover {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// The largest block of pixels read at once, in pixels (OpenCV's own default limit): a corrupt
// header cannot make a reader allocate without bound.
constexpr int64_t kMaxPixels = int64_t{1} << 30;
// Samples read from GDAL per call (as doubles: 8 MiB).
constexpr int64_t kStripSamples = int64_t{1} << 20;
constexpr char kLocalFrame[] = "rover-bench local frame (x east, y north, metres)";

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw InputError(path + ": " + what);
}

// GDAL's errors on this thread while one lives, kept instead of printed. The first failure is
// the cause; what follows it repeats it with context ("IReadBlock failed at ...").
class GdalErrors {
 public:
  GdalErrors() {
    static std::once_flag once;
    std::call_once(once, [] { GDALAllRegister(); });
    CPLPushErrorHandlerEx(&GdalErrors::Collect, this);
  }
  ~GdalErrors() { CPLPopErrorHandler(); }
  GdalErrors(const GdalErrors&) = delete;
  GdalErrors& operator=(const GdalErrors&) = delete;

  bool failed() const { return failed_; }
  // The first failure's message, or `otherwise` if there was none.
  std::string First(const std::string& otherwise) const {
    return first_.empty() ? otherwise : first_;
  }

 private:
  static void CPL_STDCALL Collect(CPLErr level, CPLErrorNum, const char* message) {
    auto* self = static_cast<GdalErrors*>(CPLGetErrorHandlerUserData());
    if (level < CE_Failure) return;  // debug output and warnings are no reason to fail
    if (!self->failed_ && message != nullptr) self->first_ = message;
    self->failed_ = true;
  }
  bool failed_ = false;
  std::string first_;
};

struct DatasetCloser {
  void operator()(void* ds) const { GDALClose(ds); }
};
using Dataset = std::unique_ptr<void, DatasetCloser>;

Dataset OpenDataset(const std::string& path) {
  return Dataset(GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr,
                            nullptr));
}

// Whether `path` names only local data: a file, or GDAL's in-memory and archive files, not its
// network file systems (/vsicurl/, /vsis3/, ...), which a scenario could otherwise make the
// bench fetch.
bool IsLocal(std::string path) {
  // GDAL takes a file system's prefix at the start of a path, and another after an archive's
  // ("/vsizip//vsicurl/...", "/vsizip/{/vsicurl/...}/...").
  while (path.rfind("/vsi", 0) == 0) {
    const size_t end = path.find('/', 1);
    const std::string system = path.substr(4, end == std::string::npos ? end : end - 4);
    if (system != "mem" && system != "zip" && system != "gzip" && system != "tar") return false;
    if (end == std::string::npos) return true;
    path.erase(0, end + 1);
    if (!path.empty() && path[0] == '{') path.erase(0, 1);
  }
  return true;
}

// The first bytes of `path`; InputError when it is missing, a directory, not a regular file
// (a pipe or a device, which could block or never end), unreadable or empty.
std::string ReadHead(const std::string& path) {
  if (!IsLocal(path)) Fail(path, "expected a local file, found a path of GDAL's network files");
  VSIStatBufL status;
  if (VSIStatExL(path.c_str(), &status,
                 VSI_STAT_EXISTS_FLAG | VSI_STAT_NATURE_FLAG | VSI_STAT_SIZE_FLAG) != 0) {
    Fail(path, "no such file");
  }
  if (VSI_ISDIR(status.st_mode)) Fail(path, "is a directory, expected an image file");
  if (!VSI_ISREG(status.st_mode)) Fail(path, "expected a regular file, found a device or pipe");
  VSILFILE* file = VSIFOpenL(path.c_str(), "rb");
  if (file == nullptr) Fail(path, std::string("cannot open for reading: ") + std::strerror(errno));
  char head[8];
  const size_t n = VSIFReadL(head, 1, sizeof(head), file);
  VSIFCloseL(file);
  if (n == 0) Fail(path, "empty file, expected an image");
  return std::string(head, n);
}

bool IsPng(const std::string& head) { return head.compare(0, 8, "\x89PNG\r\n\x1a\n", 8) == 0; }
bool IsTiff(const std::string& head) {
  return head.size() >= 4 &&
         ((head[0] == 'I' && head[1] == 'I' && head[3] == 0 && (head[2] == 42 || head[2] == 43)) ||
          (head[0] == 'M' && head[1] == 'M' && head[2] == 0 && (head[3] == 42 || head[3] == 43)));
}

std::string FormatName(const char* driver) {
  const std::string name = driver != nullptr ? driver : "?";
  return name == "GTiff" || name == "COG" ? "TIFF" : name;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Metres per `unit` (a band's unit of heights), or 0 if it is not a length this knows.
double UnitMetres(const std::string& unit) {
  const std::string u = Lower(unit);
  if (u.empty() || u == "m" || u == "metre" || u == "metres" || u == "meter" || u == "meters") {
    return 1.0;
  }
  if (u == "km" || u == "kilometre" || u == "kilometres" || u == "kilometer" ||
      u == "kilometers") {
    return 1000.0;
  }
  if (u == "cm" || u == "centimetre" || u == "centimetres" || u == "centimeter" ||
      u == "centimeters") {
    return 0.01;
  }
  if (u == "mm" || u == "millimetre" || u == "millimetres" || u == "millimeter" ||
      u == "millimeters") {
    return 0.001;
  }
  if (u == "ft" || u == "foot" || u == "feet") return 0.3048;
  return 0.0;
}

// The georeferencing of `ds`, checked to be north-up in a CRS of lengths.
std::optional<RasterGeoreference> ReadGeoreference(GDALDatasetH ds, const std::string& path) {
  double gt[6] = {0, 1, 0, 0, 0, 1};
  const bool has_transform = GDALGetGeoTransform(ds, gt) == CE_None &&
                             !(gt[0] == 0 && gt[1] == 1 && gt[2] == 0 && gt[3] == 0 &&
                               gt[4] == 0 && gt[5] == 1);
  if (!has_transform) {
    if (GDALGetGCPCount(ds) > 0) {
      Fail(path, "expected a geotransform (or no georeferencing), found " +
                     std::to_string(GDALGetGCPCount(ds)) +
                     " ground control points only; warp it to a north-up grid first "
                     "(gdalwarp)");
    }
    return std::nullopt;
  }
  for (double v : gt) {
    if (!std::isfinite(v)) Fail(path, "expected a finite geotransform, found " + ReadableText(v));
  }
  if (gt[2] != 0.0 || gt[4] != 0.0) {
    Fail(path, "expected a north-up geotransform, found a rotated or sheared one (row rotation " +
                   ReadableText(gt[2]) + ", column rotation " + ReadableText(gt[4]) +
                   "); resample it north-up first (gdalwarp)");
  }
  if (!(gt[1] > 0.0) || !(gt[5] < 0.0)) {
    Fail(path, "expected a north-up geotransform (pixel width > 0, pixel height < 0), found a "
               "pixel size of " + ReadableText(gt[1]) + " x " + ReadableText(gt[5]));
  }
  RasterGeoreference g;
  if (OGRSpatialReferenceH srs = GDALGetSpatialRef(ds); srs != nullptr) {
    const char* name = OSRGetName(srs);
    g.crs_name = name != nullptr ? name : "unnamed";
    if (OSRIsGeographic(srs) || OSRIsGeocentric(srs)) {
      const bool geographic = OSRIsGeographic(srs);
      Fail(path, "expected a projected CRS in metres, found the " +
                     std::string(geographic ? "geographic" : "geocentric") + " CRS '" +
                     g.crs_name +
                     (geographic ? "' (coordinates in degrees, not lengths)"
                                 : "' (coordinates from the body's centre, not a map)") +
                     "; project it first (gdalwarp -t_srs, e.g. an equirectangular projection "
                     "of the body)");
    }
    char* unit_name = nullptr;
    g.crs_unit_metres = OSRGetLinearUnits(srs, &unit_name);
    if (!(g.crs_unit_metres > 0.0) || !std::isfinite(g.crs_unit_metres)) {
      Fail(path, "expected a CRS whose unit is a length, found '" + g.crs_name + "' in " +
                     (unit_name != nullptr ? unit_name : "an unknown unit"));
    }
    char* wkt = nullptr;
    if (OSRExportToWkt(srs, &wkt) == OGRERR_NONE && wkt != nullptr) g.crs_wkt = wkt;
    CPLFree(wkt);
  }
  const double u = g.crs_unit_metres;
  g.west = gt[0] * u;
  g.north = gt[3] * u;
  g.pixel_x = gt[1] * u;
  g.pixel_y = -gt[5] * u;
  return g;
}

// Checks a block of pixels about to be read: not empty, not beyond kMaxPixels, within the
// memory limit at `bytes_per_pixel`.
void CheckBlock(const RasterFile& file, const PixelWindow& w, double bytes_per_pixel) {
  const bool whole = w.cols == file.cols && w.rows == file.rows;
  const std::string what = std::string(whole ? "an image" : "a crop") + " of " +
                           std::to_string(w.cols) + " x " + std::to_string(w.rows) + " pixels";
  if (w.cols <= 0 || w.rows <= 0) {
    Fail(file.path, "empty image (" + std::to_string(w.cols) + " x " + std::to_string(w.rows) +
                        " pixels), expected at least one pixel");
  }
  if (w.cols > kMaxPixels / w.rows) {
    Fail(file.path, what + ", expected at most " + std::to_string(kMaxPixels) + " pixels");
  }
  CheckInputMemory(file.path, what,
                   static_cast<double>(w.cols) * static_cast<double>(w.rows) * bytes_per_pixel);
}

}  // namespace

std::string RasterFile::Describe() const {
  const std::string channels = std::to_string(bands) + "-channel ";
  if (format == "PNG") {
    return std::to_string(bits) + "-bit " + channels + "PNG" + (palette ? " with a palette" : "");
  }
  const char* kinds[] = {"unsigned integer", "signed integer", "float", "complex"};
  return std::to_string(bits) + "-bit " + kinds[static_cast<int>(sample)] + " " + channels +
         format;
}

RasterFile OpenRasterFile(const std::filesystem::path& p) {
  RasterFile f;
  f.path = p.string();
  const std::string head = ReadHead(f.path);
  GdalErrors errors;
  const Dataset ds = OpenDataset(f.path);
  if (ds == nullptr) {
    const std::string why = errors.First("GDAL cannot open it");
    if (IsPng(head)) Fail(f.path, "corrupt PNG: " + why);
    if (IsTiff(head)) Fail(f.path, "corrupt TIFF: " + why);
    Fail(f.path,
         "expected a raster file GDAL reads (GeoTIFF, PNG, PDS, PDS4, ISIS3, ...), found " +
             (errors.failed() ? "one it cannot open (" + why + ")"
                              : std::string("a file no GDAL driver recognises")));
  }
  f.format = FormatName(GDALGetDriverShortName(GDALGetDatasetDriver(ds.get())));
  if (char** list = GDALGetFileList(ds.get()); list != nullptr) {
    for (char** it = list; *it != nullptr; ++it) f.files.emplace_back(*it);
    CSLDestroy(list);
  }
  if (f.files.empty()) f.files.push_back(f.path);
  f.cols = GDALGetRasterXSize(ds.get());
  f.rows = GDALGetRasterYSize(ds.get());
  f.bands = GDALGetRasterCount(ds.get());
  if (f.cols <= 0 || f.rows <= 0) {
    Fail(f.path, "empty image (" + std::to_string(f.cols) + " x " + std::to_string(f.rows) +
                     " pixels), expected at least one pixel");
  }
  if (f.bands < 1) Fail(f.path, "expected a raster with a band of values, found no band");
  GDALRasterBandH band = GDALGetRasterBand(ds.get(), 1);
  const GDALDataType type = GDALGetRasterDataType(band);
  f.bits = GDALGetDataTypeSizeBits(type);
  f.sample = GDALDataTypeIsComplex(type)    ? RasterFile::Sample::kComplex
             : GDALDataTypeIsFloating(type) ? RasterFile::Sample::kFloat
             : GDALDataTypeIsSigned(type)   ? RasterFile::Sample::kSigned
                                            : RasterFile::Sample::kUnsigned;
  f.palette = GDALGetRasterColorTable(band) != nullptr;
  int has = 0;
  const double scale = GDALGetRasterScale(band, &has);
  if (has) f.scale = scale;
  const double offset = GDALGetRasterOffset(band, &has);
  if (has) f.offset = offset;
  if (const char* unit = GDALGetRasterUnitType(band); unit != nullptr) f.unit = unit;
  const double nodata = GDALGetRasterNoDataValue(band, &has);
  if (has) f.nodata = nodata;
  f.georef = ReadGeoreference(ds.get(), f.path);
  if (errors.failed()) Fail(f.path, "corrupt " + f.format + ": " + errors.First(""));
  return f;
}

DemSamples DemSamplesOf(const RasterFile& f) {
  const std::string expected =
      "expected a DEM: one band of 16-bit integers, of floats, or of integers the file gives a "
      "scale or a unit for";
  if (f.bands != 1 || f.palette || f.sample == RasterFile::Sample::kComplex) {
    Fail(f.path, expected + ", found " + f.Describe());
  }
  const double unit = UnitMetres(f.unit);
  if (unit == 0.0) {
    Fail(f.path, "expected heights in a unit of length (m, km, cm, mm or ft; none = m), found "
                 "the band's unit '" + f.unit + "'");
  }
  const bool physical = f.scale || f.offset || !f.unit.empty();
  if (f.sample == RasterFile::Sample::kFloat || physical) {
    DemSamples s;
    s.scale = f.scale.value_or(1.0) * unit;
    s.offset = f.offset.value_or(0.0) * unit;
    if (!std::isfinite(s.scale) || s.scale == 0.0 || !std::isfinite(s.offset)) {
      Fail(f.path, "expected a finite non-zero scale and a finite offset of the heights, found "
                   "scale " + ReadableText(s.scale) + ", offset " + ReadableText(s.offset));
    }
    return s;
  }
  if (f.bits == 16) return DemSamples{true, 1.0, 0.0};
  Fail(f.path, expected + ", found " + f.Describe());
}

RasterValues ReadRasterValues(const RasterFile& f, const PixelWindow& w,
                              const SampleTransform& t, double extra_bytes_per_pixel) {
  const int64_t strip_rows = std::clamp<int64_t>(kStripSamples / std::max<int64_t>(w.cols, 1), 1,
                                                 std::max<int64_t>(w.rows, 1));
  // The values, and a strip of samples as doubles.
  CheckBlock(f, w,
             4.0 + extra_bytes_per_pixel + 8.0 * static_cast<double>(strip_rows) /
                                               static_cast<double>(std::max<int64_t>(w.rows, 1)));
  if (w.col < 0 || w.row < 0 || w.col + w.cols > f.cols || w.row + w.rows > f.rows) {
    throw std::invalid_argument("ReadRasterValues: window outside " + f.path);
  }
  GdalErrors errors;
  const Dataset ds = OpenDataset(f.path);
  if (ds == nullptr) Fail(f.path, "cannot open again: " + errors.First("GDAL cannot open it"));
  GDALRasterBandH band = GDALGetRasterBand(ds.get(), 1);
  {
    // GDAL reads a file's tiles (or strips) whole, whatever the window: a few bytes of file can
    // declare tiles of gigabytes (found by fuzz_dem_tiff).
    int block_x = 0, block_y = 0;
    GDALGetBlockSize(band, &block_x, &block_y);
    CheckInputMemory(f.path,
                     "its tiles of " + std::to_string(block_x) + " x " + std::to_string(block_y) +
                         " pixels (read whole)",
                     static_cast<double>(block_x) * static_cast<double>(block_y) *
                         GDALGetDataTypeSizeBytes(GDALGetRasterDataType(band)));
  }
  const bool identity = t.scale == 1.0 && t.offset == 0.0;
  const bool nodata = f.nodata && !std::isnan(*f.nodata);
  const double nodata_value = nodata ? *f.nodata : 0.0;
  RasterValues out(w.rows, w.cols);
  std::vector<double> strip(static_cast<size_t>(strip_rows * w.cols));
  for (int64_t r0 = 0; r0 < w.rows; r0 += strip_rows) {
    const int64_t n = std::min(strip_rows, w.rows - r0);
    const CPLErr read = GDALRasterIO(band, GF_Read, static_cast<int>(w.col),
                                     static_cast<int>(w.row + r0), static_cast<int>(w.cols),
                                     static_cast<int>(n), strip.data(), static_cast<int>(w.cols),
                                     static_cast<int>(n), GDT_Float64, 0, 0);
    if (read != CE_None || errors.failed()) {
      Fail(f.path, "corrupt or truncated " + f.format + ": " +
                       errors.First("GDAL cannot read rows " + std::to_string(w.row + r0) +
                                    " to " + std::to_string(w.row + r0 + n - 1)));
    }
    for (int64_t r = 0; r < n; ++r) {
      const double* samples = strip.data() + r * w.cols;
      float* row = out.data() + (r0 + r) * w.cols;
      for (int64_t c = 0; c < w.cols; ++c) {
        const double v = samples[c];
        if (std::isnan(v) || (nodata && v == nodata_value)) {
          row[c] = kNaN;
          continue;
        }
        row[c] = identity ? static_cast<float>(v) : static_cast<float>(v * t.scale + t.offset);
        if (t.finite && std::isinf(row[c])) {
          Fail(f.path, "expected finite values or no data, found " + ReadableText(row[c]) +
                           " at row " + std::to_string(w.row + r0 + r) + ", column " +
                           std::to_string(w.col + c));
        }
      }
    }
  }
  return out;
}

void WriteFloatGeoTiff(const std::filesystem::path& path, const RasterValues& values,
                       const RasterGeoreference& georef, const std::string& description) {
  const std::string where = "cannot write GeoTIFF " + path.string() + ": ";
  const auto cols = static_cast<uint64_t>(values.cols());
  const auto rows = static_cast<uint64_t>(values.rows());
  if (cols == 0 || rows == 0 || cols > (uint64_t{1} << 30) || rows > (uint64_t{1} << 30)) {
    throw std::invalid_argument(where + std::to_string(cols) + " x " + std::to_string(rows) +
                                " pixels");
  }
  GdalErrors errors;
  GDALDriverH driver = GDALGetDriverByName("GTiff");
  if (driver == nullptr) throw std::runtime_error(where + "GDAL has no GTiff driver");
  // Strips of about 64 KiB; classic TIFF addresses 4 GiB, so above ~3.5 GiB of pixels BigTIFF.
  const uint64_t rows_per_strip = std::max<uint64_t>(1, (uint64_t{1} << 16) / (4 * cols));
  const bool big = cols * rows * 4 > (uint64_t{7} << 29);
  char** options = nullptr;
  options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
  options = CSLSetNameValue(options, "PREDICTOR", "3");
  options = CSLSetNameValue(options, "BLOCKYSIZE", std::to_string(rows_per_strip).c_str());
  options = CSLSetNameValue(options, "BIGTIFF", big ? "YES" : "NO");
  Dataset ds(GDALCreate(driver, path.c_str(), static_cast<int>(cols),
                              static_cast<int>(rows), 1, GDT_Float32, options));
  CSLDestroy(options);
  if (ds == nullptr) throw std::runtime_error(where + errors.First("GDAL cannot create it"));
  double transform[6] = {georef.west, georef.pixel_x, 0.0, georef.north, 0.0, -georef.pixel_y};
  GDALSetGeoTransform(ds.get(), transform);
  OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
  if (georef.crs_wkt.empty()) {
    OSRSetLocalCS(srs, kLocalFrame);
    OSRSetLinearUnits(srs, SRS_UL_METER, 1.0);
  } else {
    const char* wkt = georef.crs_wkt.c_str();
    OSRImportFromWkt(srs, const_cast<char**>(&wkt));
  }
  GDALSetSpatialRef(ds.get(), srs);
  OSRRelease(srs);
  GDALSetMetadataItem(ds.get(), "TIFFTAG_IMAGEDESCRIPTION", description.c_str(), nullptr);
  GDALSetMetadataItem(ds.get(), "TIFFTAG_SOFTWARE", "rover-bench", nullptr);
  GDALRasterBandH band = GDALGetRasterBand(ds.get(), 1);
  GDALSetRasterNoDataValue(band, std::numeric_limits<double>::quiet_NaN());
  // GDAL copies the pixels into its own blocks; it does not write through the pointer.
  const CPLErr written = GDALRasterIO(band, GF_Write, 0, 0, static_cast<int>(cols), static_cast<int>(rows),
               const_cast<float*>(values.data()), static_cast<int>(cols),
               static_cast<int>(rows), GDT_Float32, 0, 0);
  GDALClose(ds.release());  // flushes: its errors count too
  if (written != CE_None || errors.failed()) {
    throw std::runtime_error(where + errors.First("GDAL failed"));
  }
}

FileDigest DigestFiles(const std::vector<std::string>& files) {
  struct ContextFree {
    void operator()(EVP_MD_CTX* c) const { EVP_MD_CTX_free(c); }
  };
  const std::unique_ptr<EVP_MD_CTX, ContextFree> context(EVP_MD_CTX_new());
  if (context == nullptr || EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("DigestFiles: OpenSSL cannot start SHA-256");
  }
  FileDigest digest;
  std::vector<unsigned char> buffer(size_t{1} << 20);
  for (const std::string& path : files) {
    VSILFILE* file = VSIFOpenL(path.c_str(), "rb");
    if (file == nullptr) Fail(path, std::string("cannot open for reading: ") + std::strerror(errno));
    size_t n = 0;
    while ((n = VSIFReadL(buffer.data(), 1, buffer.size(), file)) > 0) {
      EVP_DigestUpdate(context.get(), buffer.data(), n);
      digest.bytes += n;
    }
    const bool error = VSIFEofL(file) == 0;  // a read that stopped before the end
    VSIFCloseL(file);
    if (error) Fail(path, "read error");
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(context.get(), md, &length);
  static const char kHex[] = "0123456789abcdef";
  for (unsigned int k = 0; k < length; ++k) {
    digest.sha256 += kHex[md[k] >> 4];
    digest.sha256 += kHex[md[k] & 15];
  }
  return digest;
}

}  // namespace rover
