# CI: a 4 m corridor between 0.6 m walls whose only way to the goal is a band of 0.15 m bumps
# across it (passable: the truth calls bumps rough, not hazard). A method must tell "slow
# down" from "never enter": the paper's roughness scores the bumps near r_stop and finds no
# path. The troughs behind the crests stay unseen until the rover is close (the LiDAR's blind
# circle then hides them), so a map method is often held before the band and recovers first
# (seeds 1-10: roughness_hazard goal on 9, in 35-58 s after 1-2 recoveries; roughness on 2).
version: 1
name: ci_bump_corridor
description: "CI: the only way to the goal crosses a band of 0.15 m bumps"
seed: 7
terrain:
  size: [30, 12]
  resolution: 0.05
  features:
    - {type: step, name: wall_north, center: [0, 4], size: [30, 4], height: 0.6}
    - {type: step, name: wall_south, center: [0, -4], size: [30, 4], height: 0.6}
    - {type: bumps, name: bumps, center: [0, 0], size: [3, 4], height: 0.15, wavelength: 0.6}
rover: {start: [-12, 0, 0]}
mission: {waypoints: [[12, 0]], goal_radius: 1.0, timeout: 60}
