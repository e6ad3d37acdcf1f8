# CI: a wall of 0.5 m rocks (1.0 m long, 0.6 m thick) across the whole field at x = 0, with
# one 3 m gap at y in [1, 4], off the straight line: the rover must find the gap.
version: 1
name: ci_gap_in_rock_wall
description: "CI: a rock wall across the field with one 3 m gap off the straight line"
seed: 7
terrain:
  size: [30, 14]
  resolution: 0.05
  features:
    - {type: rock, name: wall_0, center: [0, -6.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_1, center: [0, -5.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_2, center: [0, -4.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_3, center: [0, -3.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_4, center: [0, -2.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_5, center: [0, -1.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_6, center: [0, -0.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_7, center: [0, 0.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_8, center: [0, 4.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_9, center: [0, 5.5], size: [1.0, 0.6, 0.5], yaw: 90}
    - {type: rock, name: wall_10, center: [0, 6.5], size: [1.0, 0.6, 0.5], yaw: 90}
rover: {start: [-12, 0, 0]}
mission: {waypoints: [[12, 0]], goal_radius: 1.0, timeout: 50}
