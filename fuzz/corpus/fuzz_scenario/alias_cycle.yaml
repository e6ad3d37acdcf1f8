version: 1
mission: &m {goal_radius: *m}
