// From a map to the navigator's speed map (docs/algorithms.md §9): the speed of one cell, whole
// speed rasters from a roughness or PTA raster or live map, and the incremental form (the cells
// a map update may have changed). Speeds in m/s: 0 = blocked, NaN = unknown.
#ifndef ROVER_CORE_NAV_SPEED_MAP_H_
#define ROVER_CORE_NAV_SPEED_MAP_H_

#include <vector>

#include "rover/core/grid_index.h"
#include "rover/core/nav/controller_params.h"
#include "rover/core/pta.h"
#include "rover/core/raster.h"
#include "rover/core/roughness.h"

namespace rover {

// §9 speed map of one cell, m/s: v(r) = v_min + (v_max - v_min)(1 - r)^kappa; 0 when r >= r_stop.
// r is clamped to [0, 1] (roughness is in it by Eq. 23); NaN gives NaN (unknown).
double SpeedFromRoughness(double r, const ControllerParams& p);
// Rasters of cell speeds in m/s, same box/cell size as the input: 0 = blocked, NaN = unknown.
// Rasters hold floats, so a roughness cell blocks when its value >= float(r_stop) (a cell that
// reads 0.9 is blocked by r_stop = 0.9 although 0.9f < 0.9).
Raster SpeedMapFromRoughness(const Raster& roughness, const ControllerParams& p);
Raster SpeedMapFromPta(const Raster& pta_score, double obstacle_threshold,  // score > it: blocked
                       const ControllerParams& p);                          // drivable: v_max
// The speed map of a live roughness map over `box`. A cell whose own points lie on one scan
// line (coverage 0, Eq. 9) has r = 1 by Eq. 17: the paper's "no confidence", not an observed
// rough surface. From a standing start most cells beyond 5 m are such cells
// (docs/algorithms.md §10), and the planner, inflating every blocked cell by the rover's half
// width, would find the rover walled in by them. So such a cell is unknown here (NaN: v_min,
// blocked within the stopping distance) until more points arrive; every other cell is
// SpeedMapFromRoughness of its r. The map itself is untouched.
Raster SpeedMapFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p);
// The speed map of a live PTA map over `box` from its kObstacle layer (so it needs only
// PtaMap::UpdateObstacles): the same raster as SpeedMapFromPta of its kScore layer with the
// map's own threshold 1 - alpha, once the scores are computed.
Raster SpeedMapFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p);

// One cell of a speed map, m/s (0 blocked, NaN unknown).
struct SpeedCell {
  CellIndex cell;
  float speed = 0;
};
// The incremental speed map: appends to *out the speed-map cells, within `box`, of the cells
// the map's last update re-evaluated (last_updated()), each exactly as
// SpeedMapFromRoughnessMap / SpeedMapFromPtaMap gives it. No other cell's speed can have
// changed since the update before, so a speed raster that held the full speed map before the
// update holds it after Navigator::UpdateSpeedMap(*out). The cost follows the cells updated,
// not the box.
void SpeedCellsFromRoughnessMap(const RoughnessMap& map, const CellBox& box,
                                const ControllerParams& p, std::vector<SpeedCell>* out);
void SpeedCellsFromPtaMap(const PtaMap& map, const CellBox& box, const ControllerParams& p,
                          std::vector<SpeedCell>* out);

}  // namespace rover

#endif  // ROVER_CORE_NAV_SPEED_MAP_H_
