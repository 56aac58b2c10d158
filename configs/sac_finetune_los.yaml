# Fine-tuning the curriculum run on detour goals, with line-of-sight subgoals:
# `python train.py --config configs/sac_finetune_los.yaml --run-name sac-los`.
# Starts from configs/sac_path_curriculum.yaml's 400k checkpoint (train that first, as
# `--run-name sac-curriculum`), with its replay buffer, and trains on the same env except
# that half the random goals are the longest detour of eight candidates (round a wall end,
# into a pocket), where the uniform goals are mostly in plain sight. Via points now count as
# reached at 0.25 m or the closest approach within 0.5 m (task.via_reach, the default).
# As configs/sac_finetune_detour.yaml, but the path observation's subgoal stays where the
# robot can drive straight to it with its radius clear (observation path.line_of_sight).
init_from: runs/sac-curriculum/checkpoints/model_400000_steps.zip
total_steps: 300000
n_envs: 2
vec_env: dummy
seed: 2
torch_threads: 1
checkpoint_every: 25000
out_dir: runs
env:
  max_steps: 500
  world: {detour_goals: 0.5}
  reward:
    progress_metric: geodesic
  observation:
    types:
      scan: {sectors: 90}
      goal: {}
      path: {lookahead: 0.6, line_of_sight: true}
      velocity: {}
