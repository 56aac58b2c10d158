# The paper's real robot: a HuanYuBot-H21X04 on Mecanum wheels with an RPLIDAR A1.
# Use: train.py with env: set to this file's content, or
#      gym.make("lim2n/Nav-v0", config="configs/env/huanyubot.yaml"). Unknown keys are rejected.
# Speeds are conservative guesses for an indoor Mecanum base; measure yours and adjust.
robot:
  kind: holonomic          # action (vx, vy, w); velocity observation [vx, vy, w]
  radius: 0.25             # m, footprint
  v_max: 0.6               # m/s forward
  v_min: 0.0               # forward only, as in the paper (no rear laser assumed)
  vy_max: 0.3              # m/s sideways: the 360° scanner's side beams see where it goes
  w_max: 1.5               # rad/s
  a_max: 1.0               # m/s^2 on the planar velocity vector
  alpha_max: 3.0           # rad/s^2
lidar:
  preset: rplidar_a1       # 360 beams, 0.15-12 m, noise 3 mm + 1% of range, 2% dropout
