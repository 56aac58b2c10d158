# The held-out map suite of Benchmark v2 (issue 19): built-in maps for evaluation only.
# Training must never see them: no configs/*.yaml or configs/env/*.yaml (and no --map) names one.
# (In a folder of its own: a .yaml directly in configs/maps, i.e. lim2n/envs/maps, is a map.)
maps: [doorway_flat, l_flat, studio]
