# The reference comparison: the paper's Marscape features and the two JSC sites of its Fig. 9,
# every method. Regenerate results/reference/ with (about 15 minutes on 2 cores):
#   build/bin/rover-bench suite scenarios/suites/reference.yaml --jobs 2 --out results/reference
version: 1
name: reference
runs:
  - {scenario: ../marscape.yaml, methods: all}
  - {scenario: ../rockyard.yaml, methods: all}
  - {scenario: ../crater.yaml, methods: all}
