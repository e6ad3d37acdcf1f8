# CI: one 0.4572 m rock (above the 0.3 m obstacle height) on the straight line to the goal: the
# map methods must go around it; `blind` hits it.
version: 1
name: ci_rock_in_path
description: "CI: one large rock on the straight line to the goal"
seed: 7
terrain:
  size: [30, 12]
  resolution: 0.05
  features:
    - {type: rock, name: rock, center: [0, 0], size: [0.6, 0.6, 0.4572], yaw: 30}
rover: {start: [-12, 0, 0]}
mission: {waypoints: [[12, 0]], goal_radius: 1.0, timeout: 40}
