# The JSC crater (the paper's Fig. 9, right): a crater 18 m across on the straight line from
# start to goal, with a raised rim and a few ejecta blocks. Its walls (about 20 degrees at the
# steepest, with the rim) are within the rover's 30 degree limits, so the rover may cross it
# slowly or skirt it; the benchmark scores either.
version: 1
name: crater
description: "JSC crater: a crater the rover crosses or skirts"
seed: 7
terrain:
  size: [50, 40]
  resolution: 0.05
  base: {type: hills, amplitude: 0.15, wavelength: 30}
  features:
    - {type: crater, name: crater, center: [0, 0], radius: 9, depth: 1.2, rim_height: 0.4}
    - {type: rock, name: ejecta_1, center: [-11.5, 3], size: [0.7, 0.5, 0.4], yaw: 20,
       shape: ellipsoid}
    - {type: rock, name: ejecta_2, center: [10.5, -4], size: [0.9, 0.6, 0.5], yaw: -40,
       shape: ellipsoid}
    - {type: rock, name: floor_rock, center: [2, -2], size: [0.6, 0.6, 0.45], yaw: 0}
rover:
  start: [-20, 0, 0]
  max_speed: 3.0
  limits: {roll: 30, pitch: 30, obstacle_height: 0.3}
mission:
  waypoints: [[20, 0]]
  goal_radius: 1.5
  timeout: 150
lidar: {model: hdl32e, rate_hz: 10, max_range: 70, range_noise: 0.02}
