# CI: flat ground, 24 m straight. Every method should reach the goal at about top speed.
version: 1
name: ci_flat_straight
description: "CI: flat ground, 24 m straight to the goal"
seed: 7
terrain: {size: [30, 10], resolution: 0.05, base: {type: flat}}
rover: {start: [-12, 0, 0]}
mission: {waypoints: [[12, 0]], goal_radius: 1.0, timeout: 30}
