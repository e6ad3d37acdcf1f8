// A north-up raster of one map layer over a box of cells: what maps hand to writers and users.
#ifndef ROVER_CORE_RASTER_H_
#define ROVER_CORE_RASTER_H_

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "rover/core/grid_index.h"

namespace rover {

using RasterValues = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Raster {
  CellBox box;             // the cells covered
  double cell_size = 0.0;  // m
  // box.rows() x box.cols(). Row 0 is the northernmost row of cells (j = box.j_max - 1) and
  // column 0 the westernmost (i = box.i_min), as in an image or a north-up GeoTIFF.
  // NaN marks an unknown cell.
  RasterValues values;

  int64_t rows() const { return box.rows(); }
  int64_t cols() const { return box.cols(); }
  // World x, y of the raster's lower-left (south-west) corner.
  double origin_x() const { return static_cast<double>(box.i_min) * cell_size; }
  double origin_y() const { return static_cast<double>(box.j_min) * cell_size; }

  // Row and column of cell c (which must lie in box).
  int64_t RowOf(CellIndex c) const { return box.j_max - 1 - c.j; }
  int64_t ColOf(CellIndex c) const { return c.i - box.i_min; }
  float& at(CellIndex c) { return values(RowOf(c), ColOf(c)); }
  float at(CellIndex c) const { return values(RowOf(c), ColOf(c)); }

  // A raster over `box` with every cell unknown.
  static Raster Unknown(const CellBox& box, double cell_size) {
    Raster r;
    r.box = box;
    r.cell_size = cell_size;
    r.values.setConstant(box.rows(), box.cols(), std::numeric_limits<float>::quiet_NaN());
    return r;
  }
};

}  // namespace rover

#endif  // ROVER_CORE_RASTER_H_
