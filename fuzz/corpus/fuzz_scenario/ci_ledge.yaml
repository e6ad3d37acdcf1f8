# CI: a 4 m x 6 m platform whose edges are 0.35 m ledges (above the 0.3 m obstacle height),
# aligned with the map grid, across the path; there is room to drive around it. The grid-aligned
# ledge is the roughness map's hard case (docs/algorithms.md §10: r only about 0.5, Eq. 16) and
# PTA's easy one.
version: 1
name: ci_ledge
description: "CI: a grid-aligned 0.35 m ledge across the path"
seed: 7
terrain:
  size: [30, 16]
  resolution: 0.05
  features:
    - {type: step, name: ledge, center: [0, 0], size: [4, 6], height: 0.35, yaw: 0}
rover: {start: [-12, 0, 0]}
mission: {waypoints: [[12, 0]], goal_radius: 1.0, timeout: 50}
