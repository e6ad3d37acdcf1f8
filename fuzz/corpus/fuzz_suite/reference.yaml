# The reference comparison: the paper's Marscape features and the two JSC sites of its Fig. 9,
# every method, 20 paired seeds (the seed draws the rock fields, the range noise and the
# localization errors; a seed makes the same world for every method). The seeds are 1 to 20,
# none chosen. Regenerate results/reference/ with (17 minutes on 2 cores here; shard it over
# machines as the README shows):
#   build/bin/rover-bench suite scenarios/suites/reference.yaml --jobs 2 --out results/reference
version: 1
name: reference
runs:
  - {scenario: ../marscape.yaml, methods: all, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]}
  - {scenario: ../rockyard.yaml, methods: all, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]}
  - {scenario: ../crater.yaml, methods: all, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]}
