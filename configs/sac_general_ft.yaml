# Fine-tuning the shipped policy (models/sac_lim2n.zip, trained in the apartment) on the
# episodes of configs/sac_general.yaml: generated homes, 0-10 walkers that do not give way,
# following and guiding (issue 20).
# `python train.py --config configs/sac_general_ft.yaml [--seed K] [--run-name NAME]`.
# The observation is the shipped policy's (scan, goal, path, velocity; no tracked people):
# init_from needs the same spaces. No planner demonstrations: the policy already drives, and
# its own experience fills the buffer first (learning_starts).
total_steps: 1000000
n_envs: 2
vec_env: dummy
seed: 0
torch_threads: 1
checkpoint_every: 25000
keep_replay_buffers: 1
eval_every: 25000
eval_episodes: 50
eval_seed: 100000
eval_env:
  world: {generated_share: 1.0, generated_seeds: [1000000, 1001000]}
demo_steps: 0
init_from: models/sac_lim2n.zip
out_dir: runs
curriculum:
  - until: 50000        # the walkers it knows (up to 4) while it meets generated homes
    env:
      pedestrians: {count: 0, count_max: 4}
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
      velocity: {}
sac:
  learning_rate: 0.0003
  buffer_size: 500000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  learning_starts: 5000
  net_arch: [256, 256]
