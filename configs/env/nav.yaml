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
  detour_goals: 0.0        # share of random goals drawn as the longest way round
  detour_candidates: 8     # goals a detour goal is picked from
pedestrians:
  count: 4                 # random pedestrians per episode
  count_max: -1            # -1: always count; else a head count drawn from count..count_max
  orca_fraction: 0.5       # share driven by ORCA; the rest by the Social Force Model
  radius: 0.25             # m
  preferred_speed: 0.8     # m/s, mean
  speed_std: 0.15          # m/s
  speed_range: [0.4, 1.3]  # m/s
  see_robot: true          # false: CrowdNav's invisible robot
  orca_robot_margin: 0.3   # m added to the robot ORCA walkers avoid (0: plain RVO2)
  goal_tolerance: 0.4      # m
  route_goals: true        # walk to random goals along the shortest path (through doors)
  goal_timeout: 30.0       # s before a stuck pedestrian takes a new goal
  spawn_distance: 1.5      # m from the robot's start
  personal_space: 0.5      # m of gap below which info flags an intrusion
  sfm:                     # Social Force Model (lim2n/envs/sfm.py)
    tau: 0.5
    ped_strength: 8.0
    ped_range: 0.3
    anisotropy: 0.35
    obstacle_strength: 10.0
    obstacle_range: 0.05
    max_speed_factor: 1.3
    side_bias: 0.3
    arrival_radius: 0.5
    ped_cutoff: 2.0
    obstacle_cutoff: 1.5
    max_substep: 0.05
  orca:                    # RVO2 via pyrvo (lim2n/envs/orca.py)
    time_horizon: 2.0
    time_horizon_obst: 1.0
    neighbor_dist: 3.0
    max_neighbors: 10
task:
  via_radius: 0.5          # m at which a via point counts as passed
  via_reach: 0.25          # m at which g^t moves on (or the closest approach within via_radius)
  follow_band: [0.8, 1.5]  # m behind the VIP
  follow_distance: 1.1
  follow_lead: 1.0         # s: g^t behind where the VIP will be this far ahead
  follow_catchup: 0.0      # g^t closer to the VIP by this many times the lag past follow_distance
  follow_success_fraction: 0.6
  vip_arrival: 0.6
  guide_near: 1.2
  guide_far: 2.5
  vip_follow_range: 2.0
  guide_arrival: 1.5
  follow_share: 0.0        # share of random episodes that follow a walking VIP
  guide_share: 0.0         # share that guide a VIP to a goal (the rest: goto; sum <= 1)
constraints:               # random told constraints in training episodes
  probability: 0.8         # share of episodes that get any
  potential_obstacles: [0, 2]
  potential_obstacle_size: [0.4, 1.2]  # m
  safety_zones: [0, 2]
  safety_margin: [0.2, 0.6]  # m
  via_points: [0, 2]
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
  monitor: 0.0             # per step the people monitor (shield) changed the command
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
shield:                    # the people monitor between policy and base (lim2n/envs/shield.py)
  enabled: false
  horizon: 2.0             # s the robot and the tracked people are predicted ahead
  margin: 0.3              # m to keep to people over the horizon
  wall_margin: 0.05        # m a turn aside keeps to the scan
  scales: [1.0, 0.75, 0.5, 0.25, 0.0]   # slowed speeds tried, fractions of the command's
  turns: [0.0, 0.5, -0.5, 1.0, -1.0]    # turns aside tried, fractions of robot.w_max
  reverse: 0.0             # m/s a step aside may back up at (0: never; needs a 360 deg scan)
  stand_last: true         # halt only where no turn aside keeps the margin (false: halt first)
