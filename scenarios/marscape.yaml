# Marscape: the paper's Table I terrain features on one field, for the side-by-side comparison
# of the roughness map and PTA (Loh, Elkaim, Curry, "Roughness Map for Autonomous Rovers").
# The rover drives the straight line y = 0 from x = -35 to x = 35 m; the features lie on that
# line or beside it, within the LiDAR's view.
#
#   1 rough hillside           hillside      rough_slope, 15 deg, 6 cm RMS, north of the path
#   2 uneven terrain, level    uneven        0.15 m bumps across the path (below PTA's 0.3 m)
#   3 summit of a hill         summit        a 2.5 m hill south of the path
#   4 crater wall              crater_wall   a crater north of the path, its rim 6 m from it
#   5 two large rocks          rock_a/rock_b 0.4572 m (18 in) tall, 0.6 m wide, beside the line
version: 1
name: marscape
description: "The paper's Table I features 1-5 on an 80 m x 80 m field"
seed: 7
terrain:
  size: [80, 80]
  resolution: 0.05
  base: {type: flat}
  features:
    - {type: rough_slope, name: hillside, center: [-20, 13], size: [12, 10], slope: 15,
       roughness: 0.06, yaw: 90}
    - {type: bumps, name: uneven, center: [-8, 0], size: [6, 6], height: 0.15, wavelength: 0.6}
    - {type: hill, name: summit, center: [20, -15], radius: 9, height: 2.5}
    - {type: crater, name: crater_wall, center: [22, 13], radius: 7, depth: 1.5, rim_height: 0.5}
    - {type: rock, name: rock_a, center: [6, 0.8], size: [0.6, 0.6, 0.4572], yaw: 30}
    - {type: rock, name: rock_b, center: [13, -0.9], size: [0.6, 0.55, 0.4572], yaw: -20}
rover:
  start: [-35, 0, 0]
  max_speed: 3.0
  limits: {roll: 30, pitch: 30, obstacle_height: 0.3}
mission:
  waypoints: [[35, 0]]
  goal_radius: 1.5
  timeout: 120
lidar: {model: hdl32e, rate_hz: 10, max_range: 70, range_noise: 0.02}
map: {cell_size: 0.2, K: 1}
pta: {delta: 0.3}
controller: {}
