# The CI regression suite: short scenarios (each under 60 s simulated), every method that says
# something on each. `.ci/run` runs it and checks it against results/ci/summary.json:
#   build/bin/rover-bench suite scenarios/suites/ci.yaml --jobs 2 --out /tmp/ci-suite
#   build/bin/rover-bench check results/ci/summary.json /tmp/ci-suite/summary.json
version: 1
name: ci
runs:
  - {scenario: ../ci/ci_flat_straight.yaml, methods: [roughness, pta, blind, roughness_hazard, gestalt]}
  - {scenario: ../ci/ci_rock_in_path.yaml, methods: all}
  - {scenario: ../ci/ci_bumps.yaml, methods: all}
  - {scenario: ../ci/ci_gap_in_rock_wall.yaml, methods: all}
  - {scenario: ../ci/ci_ledge.yaml, methods: all}
  - {scenario: ../ci/ci_bump_corridor.yaml, methods: all}
