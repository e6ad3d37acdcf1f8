# The reference comparison: the paper's Marscape features and the two JSC sites of its Fig. 9,
# every method, three seeds (the seed draws the rock fields, the range noise and the
# localization errors). Regenerate results/reference/ with (about 4 minutes on 2 cores):
#   build/bin/rover-bench suite scenarios/suites/reference.yaml --jobs 2 --out results/reference
version: 1
name: reference
runs:
  - {scenario: ../marscape.yaml, methods: all, seeds: [7, 8, 9]}
  - {scenario: ../rockyard.yaml, methods: all, seeds: [7, 8, 9]}
  - {scenario: ../crater.yaml, methods: all, seeds: [7, 8, 9]}
