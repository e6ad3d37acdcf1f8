version: 1
runs:
  - &e {scenario: a.yaml, seeds: &s [1, 2]}
  - {scenario: b.yaml, seeds: *s, set: {x: &v [1, [2, 3]], y: *v}}
