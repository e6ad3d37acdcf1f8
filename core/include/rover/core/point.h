// A LiDAR return or DEM sample as the maps ingest it.
#ifndef ROVER_CORE_POINT_H_
#define ROVER_CORE_POINT_H_

namespace rover {

// A point in the world frame (x east, y north, z up), metres, with its acquisition time in
// seconds (any epoch; only differences matter). DEM samples use t = 0.
struct Point {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double t = 0.0;
};

}  // namespace rover

#endif  // ROVER_CORE_POINT_H_
