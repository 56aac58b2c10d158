# Benchmark v2: `python evaluate.py --out results` (lim2n/bench). Every cell is a map, a
# scenario, a test and a method; episode k of every cell has seed `seed + k`, so the methods
# meet the same starts and walkers and are compared pair by pair.
maps: [apartment, doorway_flat, l_flat, studio]   # the apartment + the held-out homes
scenarios: [static, pedestrian, crowd]
methods: [lim2n, rl_without_ci, planner_with_ci]
tests: ["1", "2", "3", "4", "5", "6"]
extra_tests: [follow, guide]      # following and guiding count like the six
episodes: 50                      # per cell, seeds 0..49
seed: 0
model: models/sac_lim2n.zip       # the shipped SAC policy (lim2n and rl_without_ci)
told: parsed                      # constraints from the language and sketch layers
parser: rules                     # the offline language backend
workers: 2
