version: 1
name: s
runs:
  - scenario: ../flat.yaml
    methods: [roughness, pta]
    seeds: [1, 2, 18446744073709551615]
    set: {terrain.size: [20, 20], map.K: 2}
  - {scenario: ../ci/ci_ledge.yaml, methods: all}
