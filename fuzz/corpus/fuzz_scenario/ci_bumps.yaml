# CI: a 6 m x 6 m patch of 0.15 m bumps across the path, lower than PTA's 0.3 m obstacle
# height: the roughness map slows the rover over them (r about 0.8), PTA sees nothing.
version: 1
name: ci_bumps
description: "CI: 0.15 m bumps across the path"
seed: 7
terrain:
  size: [30, 12]
  resolution: 0.05
  features:
    - {type: bumps, name: bumps, center: [0, 0], size: [6, 6], height: 0.15, wavelength: 0.6}
rover: {start: [-12, 0, 0]}
mission: {waypoints: [[12, 0]], goal_radius: 1.0, timeout: 45}
