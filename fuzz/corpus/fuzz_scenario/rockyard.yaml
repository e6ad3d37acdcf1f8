# The JSC rock yard (the paper's Fig. 9, left): gently rolling ground strewn with rocks
# (Golombek-Rapp size-frequency, rock area fraction k = 0.08) and several large rocks, some of
# them on the straight line from start to goal, so the rover has to pick its way through.
version: 1
name: rockyard
description: "JSC rock yard: a rock field with several large rocks"
seed: 7
terrain:
  size: [50, 40]
  resolution: 0.05
  base: {type: hills, amplitude: 0.2, wavelength: 20}
  features:
    - {type: rock_field, name: rock_field, center: [0, 0], radius: 12, k: 0.08,
       min_diameter: 0.1, max_diameter: 0.8}
    - {type: rock, name: large_rock_1, center: [-8, 0.4], size: [1.0, 0.8, 0.6], yaw: 15,
       shape: ellipsoid}
    - {type: rock, name: large_rock_2, center: [-2, -2.5], size: [1.2, 0.9, 0.7], yaw: -30,
       shape: ellipsoid}
    - {type: rock, name: large_rock_3, center: [3, 0.9], size: [0.9, 0.9, 0.55], yaw: 60}
    - {type: rock, name: large_rock_4, center: [7, -1.2], size: [1.4, 1.0, 0.8], yaw: 10,
       shape: ellipsoid}
    - {type: rock, name: large_rock_5, center: [10, 3], size: [0.8, 0.7, 0.5], yaw: 45}
    - {type: rock, name: large_rock_6, center: [-5, 4.5], size: [1.1, 0.8, 0.65], yaw: -60,
       shape: ellipsoid}
rover:
  start: [-20, 0, 0]
  max_speed: 3.0
  limits: {roll: 30, pitch: 30, obstacle_height: 0.3}
mission:
  waypoints: [[20, 0]]
  goal_radius: 1.5
  timeout: 150
lidar: {model: hdl32e, rate_hz: 10, max_range: 70, range_noise: 0.02}
