# The paper's benchmark: `python evaluate.py --out results` (see lim2n/benchmarking.py).
scenarios: [static, pedestrian]
methods: [lim2n, rl_without_ci, planner_with_ci]
tests: ["1", "2", "3", "4", "5", "6"]
extra_tests: [follow, guide]      # following and guiding, reported per test
episodes: 10                      # per test, method and scenario, seeds 0..9
seed: 0
model: models/sac_lim2n.zip       # the shipped SAC policy (lim2n and rl_without_ci)
told: parsed                      # constraints from the language and sketch layers
parser: rules                     # the offline language backend
workers: 2
