# lim2n/Nav-v0 with every setting spelled out (these are the defaults).
# Use: gym.make("lim2n/Nav-v0", config="configs/env/nav.yaml"). Unknown keys are rejected.
dt: 0.1                    # control period, s
max_steps: 500             # truncation limit, steps
goal_tolerance: 0.3        # m from robot centre to goal that counts as reached
randomize_obstacles: true  # two random squares and four random segments per episode
robot:                     # unicycle, forward only
  kind: unicycle           # or holonomic: a Mecanum base, action (vx, vy, w)
  radius: 0.2              # m
  v_max: 0.6               # m/s
  v_min: 0.0               # m/s; below 0 allows reversing
  vy_max: 0.4              # m/s sideways (holonomic only)
  w_max: 1.5               # rad/s
  a_max: 1.5               # m/s^2
  alpha_max: 4.0           # rad/s^2
lidar:                     # RPLIDAR A1 (noise-free; preset: rplidar_a1 adds its noise)
  preset: ""               # a named set of values the keys below override
  num_beams: 360
  fov: 6.283185307179586   # rad (a full turn)
  range_min: 0.15          # m
  range_max: 12.0          # m
  noise_std: 0.0           # m, Gaussian on hits
  noise_rel: 0.0           # more noise std as a fraction of the range
  dropout: 0.0             # probability a beam returns nothing
world:
  map: apartment           # built-in name or path to a map YAML
  resolution: 0.05         # m per raster cell
  num_squares: 2
  square_size: [0.3, 0.7]  # m, side length range
  num_segments: 4
  segment_length: [0.5, 1.5]  # m
  obstacle_gap: 0.6        # m kept free around each random obstacle
  start_goal_min_distance: 3.0  # m
  spawn_clearance: 0.15    # m beyond the robot radius at start and goal
reward:                    # CrowdNav-style; terms in info["reward_terms"]
  success: 10.0
  collision: -10.0
  progress: 1.0            # per m gained toward g^t
  step: -0.01
  timeout: 0.0
  hazard: -0.5             # every step on a potential obstacle or in a safety zone
  waypoint: 1.0            # per via point passed
  proximity: 0.0            # per step, per m inside proximity_margin of an obstacle
  proximity_margin: 0.25   # m of free distance
  discomfort: 0.0          # per step, per m inside a person's personal_space
  progress_metric: euclidean  # or geodesic: path length on the known map (envs/guidance.py)
observation:
  types:                   # name -> params, in order
    scan: {sectors: 0}     # 0 keeps all beams; e.g. 90 min-pools into 90 sectors
    goal: {max_distance: 12.0}
    velocity: {}
  flatten: false           # true: one Box for an MLP instead of a Dict
render:
  pixels_per_metre: 50.0
  ray_stride: 6
  trail: true
