# Flat ground and nothing else: the noise floor of each map (docs/algorithms.md §10: lone
# rough cells from 2 cm range noise, single-scan-line cells at the start) and the rover's top
# speed.
version: 1
name: flat
description: "Flat ground, 40 m straight"
seed: 7
terrain:
  size: [60, 20]
  resolution: 0.05
  base: {type: flat}
rover:
  start: [-20, 0, 0]
mission:
  waypoints: [[20, 0]]
  timeout: 60
