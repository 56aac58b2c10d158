# A smoke run of the benchmark (CI): one episode of tests 1, 2 and follow per method, on the
# apartment and one held-out map, in the three scenarios.
scenarios: [static, pedestrian, crowd]
maps: [apartment, studio]
methods: [lim2n, rl_without_ci, planner_with_ci]
tests: ["1", "2"]
extra_tests: [follow]
episodes: 1
seed: 0
model: models/sac_lim2n.zip
told: parsed
parser: rules
workers: 2
