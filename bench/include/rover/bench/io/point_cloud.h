// Readers of LiDAR point clouds (PCD, PLY, plain text) and the PCD writer of simulated scans.
// Hand-written, no PCL: each reader loads the whole file in one read and decodes it in place.
#ifndef ROVER_BENCH_IO_POINT_CLOUD_H_
#define ROVER_BENCH_IO_POINT_CLOUD_H_

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rover/core/point.h"

namespace rover::bench {

struct PointCloudStats {
  // "pcd-ascii", "pcd-binary", "pcd-binary_compressed", "ply-ascii",
  // "ply-binary_little_endian", "ply-binary_big_endian" or "xyz".
  std::string format;
  int64_t points_read = 0;        // points decoded from the file, dropped ones included
  int64_t dropped_nonfinite = 0;  // points dropped because x, y, z or t was NaN or inf
  bool has_time = false;          // the file carries a time (field t/time/timestamp, 4th column)
};

struct PointCloud {
  std::vector<rover::Point> points;  // points_read - dropped_nonfinite points, in file order
  PointCloudStats stats;
};

// Reads a point cloud. The format follows the extension (case-insensitive):
//   .pcd  PCD v0.7, DATA ascii | binary | binary_compressed (LZF, column-major); fields of any
//         type I/U/F and size 1/2/4/8, any COUNT; x, y, z and the first field named t, time or
//         timestamp are used (element 0 when COUNT > 1), every other field is skipped.
//   .ply  PLY 1.0, ascii | binary_little_endian | binary_big_endian; properties x, y, z and
//         t/time/timestamp of element vertex, of any scalar type; other elements (faces with
//         list properties, ...) are skipped.
//   other extensions: a file starting with "ply" or a PCD header ("# .PCD", "VERSION") is read
//         as such; anything else is text, one point per line `x y z [t]` separated by
//         whitespace or a comma, blank lines and lines starting with '#' skipped.
// Time values are taken as they are (seconds, any epoch); a missing time gives t = 0.
// Points with a non-finite coordinate or time are dropped and counted, never an error; finite
// values are kept as they are (the maps drop and count those beyond kMaxMapCoordinate). Header
// arithmetic (SIZE x COUNT, POINTS x point size, list lengths) is checked for overflow before
// it is used.
// Throws InputError (message names the file, the line or byte offset, what was expected and
// what was found) on a missing, unreadable or empty file, a malformed header, a missing x/y/z
// field, POINTS != WIDTH * HEIGHT, truncated or corrupt binary data, or a bad text line.
PointCloud ReadPointCloud(const std::filesystem::path& path);

// The same for a file's bytes already in memory: `name` stands for the file (its extension
// chooses the format as above, and every message names it).
PointCloud ParsePointCloud(std::string_view bytes, const std::filesystem::path& name);

// One return of the simulated LiDAR as it is written to scan files.
struct PcdPoint {
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;
  float intensity = 0.0f;
  uint16_t ring = 0;
  double t = 0.0;  // s
};

// The sensor pose recorded in the PCD VIEWPOINT line: translation, then unit quaternion.
struct PcdViewpoint {
  double tx = 0.0;
  double ty = 0.0;
  double tz = 0.0;
  double qw = 1.0;
  double qx = 0.0;
  double qy = 0.0;
  double qz = 0.0;
};

// Writes a PCD v0.7 file, DATA binary (little-endian), FIELDS x y z intensity ring t,
// SIZE 4 4 4 4 2 8, TYPE F F F F U F, WIDTH = points.size(), HEIGHT 1, through
// WriteFileAtomically (rover/bench/common/atomic_file.h): readers never see a partial file.
// Throws std::runtime_error on an I/O failure (the temporary file is removed).
void WritePcd(const std::filesystem::path& path, std::span<const PcdPoint> points,
              const PcdViewpoint& viewpoint);

}  // namespace rover::bench

#endif  // ROVER_BENCH_IO_POINT_CLOUD_H_
