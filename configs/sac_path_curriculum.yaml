# The shipped policy's config (models/sac_lim2n.zip is its 400k checkpoint):
# `python train.py --config configs/sac_path_curriculum.yaml`.
# As configs/sac_path_demo.yaml (path observation, geodesic progress, 50k steps of planner
# demonstrations), with a curriculum: fewer random obstacles, pedestrians and constraints
# in the first 200k steps, then the full env (the env section as written). The held-out
# evaluation and the demonstrations use the full env throughout.
total_steps: 1000000
n_envs: 2
vec_env: dummy          # both envs in the training process: one core per run
seed: 0
torch_threads: 1
checkpoint_every: 25000
demo_steps: 50000       # PlannerWithCI on training episodes, stored before learning
out_dir: runs
curriculum:
  - until: 100000       # one pedestrian, two random obstacles, constraints in half the episodes
    env:
      pedestrians: {count: 1}
      world: {num_squares: 1, num_segments: 1}
      constraints: {probability: 0.5}
  - until: 200000       # two pedestrians, four random obstacles
    env:
      pedestrians: {count: 2}
      world: {num_squares: 2, num_segments: 2}
env:
  max_steps: 500
  reward:
    progress_metric: geodesic
  observation:
    types:
      scan: {sectors: 90}    # min-pooled 360 -> 90 beams for the MLP
      goal: {}
      path: {lookahead: 0.6}
      velocity: {}
sac:
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  learning_starts: 5000
  net_arch: [256, 256]
