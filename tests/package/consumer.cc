// Maps a flat 2 m x 2 m patch with a 0.5 m post filling one 0.2 m cell through the installed
// library; prints "flat <r> post <r> pta <obstacle>".
#include <cstdio>

#include "rover/core/pta.h"
#include "rover/core/roughness.h"

int main() {
  rover::RoughnessMap map(rover::RoughnessParams{});
  rover::PtaMap pta(rover::PtaParams{});
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 40; ++c) {
      const double x = (c + 0.5) * 0.05, y = (r + 0.5) * 0.05;
      const double z = (x > 1.4 && x < 1.6 && y > 1.4 && y < 1.6) ? 0.5 : 0.0;
      map.AddPoint({x, y, z, 0.0});
      pta.AddPoint({x, y, z, 0.0});
    }
  }
  map.Update();
  pta.Update();
  std::printf("flat %.3f post %.3f pta %.0f\n",
              map.Value(rover::RoughnessLayer::kRoughness, rover::CellOf(0.5, 0.5, 0.2)),
              map.Value(rover::RoughnessLayer::kRoughness, rover::CellOf(1.5, 1.5, 0.2)),
              pta.Value(rover::PtaLayer::kObstacle, rover::CellOf(1.5, 1.5, 0.2)));
  return 0;
}
