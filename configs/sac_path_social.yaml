# As configs/sac_path_demo.yaml (planner demonstrations first), plus what should keep the
# robot off people and walls: the pedestrians observation (the four nearest tracked people,
# position and velocity) and dense warnings before contact (reward.proximity near
# obstacles, reward.discomfort inside personal space):
# `python train.py --config configs/sac_path_social.yaml`.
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
    proximity: -1.0        # per step, per m inside 0.25 m of an obstacle
    discomfort: -1.0       # per step, per m inside a person's 0.5 m personal space
  observation:
    types:
      scan: {sectors: 90}    # min-pooled 360 -> 90 beams for the MLP
      goal: {}
      path: {lookahead: 0.6}
      pedestrians: {k: 4}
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
