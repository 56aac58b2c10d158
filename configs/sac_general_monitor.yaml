# configs/sac_general.yaml with the people monitor in the loop (issue 20):
# `python train.py --config configs/sac_general_monitor.yaml [--seed K] [--run-name NAME]`.
# The monitor (lim2n/envs/shield.py) slows or turns the policy's command where a tracked
# person would come within 0.3 m in 2 s. The monitor is part of the world the policy acts in:
# the replay buffer keeps the policy's action (sac.store_action: policy), and each step the
# monitor changed costs reward.monitor, so the policy learns to need it less. The held-out
# evaluation runs with it on too: policy and monitor are scored as the system they ship as
# (the benchmark: --env shield.enabled=true).
total_steps: 2000000
n_envs: 2
vec_env: dummy          # both envs in the training process: one core per run
seed: 0
torch_threads: 1
checkpoint_every: 25000
keep_replay_buffers: 1  # a resume needs the newest; each is about 0.5 GB
eval_every: 25000
eval_episodes: 50
eval_seed: 100000
eval_env:
  world: {generated_share: 1.0, generated_seeds: [1000000, 1001000]}
demo_steps: 50000       # PlannerWithCI on training episodes, stored before learning
out_dir: runs
curriculum:
  - until: 100000       # half the episodes in generated homes, up to 3 walkers
    env:
      world: {generated_share: 0.5, num_squares: 1, num_segments: 2}
      pedestrians: {count: 0, count_max: 3}
      constraints: {probability: 0.5}
  - until: 250000       # up to 6 walkers
    env:
      pedestrians: {count: 0, count_max: 6}
env:
  max_steps: 500
  world: {generated_share: 0.75, detour_goals: 0.5}
  pedestrians: {count: 0, count_max: 10, orca_robot_margin: 0.0}
  task: {follow_share: 0.15, guide_share: 0.15}
  reward:
    progress_metric: geodesic
    monitor: -0.1        # per step the monitor changed the command (progress pays ~0.05)
  shield: {enabled: true}
  observation:
    types:
      scan: {sectors: 90}
      goal: {}
      path: {lookahead: 0.6, line_of_sight: true}
      pedestrians: {k: 6}
      velocity: {}
    flatten: true        # one Box for the MLP (SBX's dict inputs must all be 1D)
sac:
  learning_rate: 0.0003
  buffer_size: 500000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  learning_starts: 5000
  net_arch: [256, 256]
