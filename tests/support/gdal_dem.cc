#include "rover/testing/gdal_dem.h"

#include <cpl_string.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <cstdlib>
#include <mutex>

#include <gtest/gtest.h>

#include "rover/testing/command.h"

namespace rover::testing {

void WriteTestDem(const std::filesystem::path& path, const TestDem& dem,
                  const std::string& driver) {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
  ASSERT_EQ(dem.values.size(), static_cast<size_t>(dem.cols) * dem.rows);
  const GDALDataType type = GDALGetDataTypeByName(dem.type.c_str());
  ASSERT_NE(type, GDT_Unknown) << dem.type;
  // Built in memory, then copied by the driver (PNG has no Create, only CreateCopy).
  GDALDatasetH mem = GDALCreate(GDALGetDriverByName("MEM"), "", dem.cols, dem.rows, 1, type,
                                nullptr);
  ASSERT_NE(mem, nullptr);
  if (dem.geotransform) {
    std::array<double, 6> gt = *dem.geotransform;
    ASSERT_EQ(GDALSetGeoTransform(mem, gt.data()), CE_None);
  }
  if (!dem.srs.empty()) {
    OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
    ASSERT_EQ(OSRSetFromUserInput(srs, dem.srs.c_str()), OGRERR_NONE) << dem.srs;
    ASSERT_EQ(GDALSetSpatialRef(mem, srs), CE_None);
    OSRRelease(srs);
  }
  GDALRasterBandH band = GDALGetRasterBand(mem, 1);
  if (dem.nodata) {
    ASSERT_EQ(GDALSetRasterNoDataValue(band, *dem.nodata), CE_None);
  }
  if (dem.scale) {
    ASSERT_EQ(GDALSetRasterScale(band, *dem.scale), CE_None);
  }
  if (dem.offset) {
    ASSERT_EQ(GDALSetRasterOffset(band, *dem.offset), CE_None);
  }
  if (!dem.unit.empty()) {
    ASSERT_EQ(GDALSetRasterUnitType(band, dem.unit.c_str()), CE_None);
  }
  std::vector<double> values = dem.values;
  ASSERT_EQ(GDALRasterIO(band, GF_Write, 0, 0, dem.cols, dem.rows, values.data(), dem.cols,
                         dem.rows, GDT_Float64, 0, 0),
            CE_None);
  GDALDatasetH out = GDALCreateCopy(GDALGetDriverByName(driver.c_str()), path.c_str(), mem,
                                    FALSE, nullptr, nullptr, nullptr);
  ASSERT_NE(out, nullptr) << path;
  GDALClose(out);
  GDALClose(mem);
}

bool GdalTranslate(const std::string& args, const std::filesystem::path& source,
                   const std::filesystem::path& target) {
  const std::string command = "gdal_translate -q " + args + " " + ShellQuoted(source.string()) +
                              " " + ShellQuoted(target.string()) + " >/dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

}  // namespace rover::testing
