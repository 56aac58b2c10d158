# As configs/sac_path.yaml, plus 50k steps of planner demonstrations in the replay buffer
# before SAC starts: `python train.py --config configs/sac_path_demo.yaml`.
# One policy for every task: random obstacles, four pedestrians, and (in 80% of episodes)
# random potential obstacles, safety zones and via points merged into the scan. Besides
# the merged scan and g^t the policy sees the next subgoal 0.6 m down the geodesic distance
# field of the known map with the told constraints drawn in (lim2n/envs/guidance.py), and
# progress is paid along that field, not the straight line (no dead ends at walls).
# The env section takes the keys of configs/env/nav.yaml (defaults where left out).
total_steps: 1000000
n_envs: 2
vec_env: dummy          # both envs in the training process: one core per run
seed: 0
torch_threads: 1
checkpoint_every: 25000
demo_steps: 50000       # PlannerWithCI on training episodes, stored before learning
out_dir: runs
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
