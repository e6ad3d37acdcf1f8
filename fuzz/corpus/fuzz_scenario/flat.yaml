# Flat ground and nothing else: the noise floor of each map (ALGORITHMS.md §10: flat r = 0.01;
# about 10% of flat cells above r = 0.5 with 2 cm range noise) and the rover's top speed.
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
