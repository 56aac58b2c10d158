# The final config of issue 20, trained with three seeds (`--seeds 0 1 2`):
# `python train.py --config configs/sac_general_seeds.yaml --seeds K --run-name gen-seeds`.
# It is configs/sac_general.yaml (generated homes and the apartment, 0-10 walkers who do not
# give way, all three tasks) cut to 200k steps, with the curriculum's stages moved to match
# (up to 3 walkers until 50k, up to 6 until 120k). Its first seed (gen-sb3-s0) held-out
# success did not rise after 100k steps in 395k, so 200k steps cost little and leave the
# machine time for three seeds. The policy ships with the people monitor on at test time
# (shield.enabled), which training with it in the loop did not beat (docs/training.md).
total_steps: 200000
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
  - until: 50000        # half the episodes in generated homes, up to 3 walkers
    env:
      world: {generated_share: 0.5, num_squares: 1, num_segments: 2}
      pedestrians: {count: 0, count_max: 3}
      constraints: {probability: 0.5}
  - until: 120000       # up to 6 walkers
    env:
      pedestrians: {count: 0, count_max: 6}
env:
  max_steps: 500
  world: {generated_share: 0.75, detour_goals: 0.5}
  pedestrians: {count: 0, count_max: 10, orca_robot_margin: 0.0}
  task: {follow_share: 0.15, guide_share: 0.15}
  reward:
    progress_metric: geodesic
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
