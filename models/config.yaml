env:
  dt: 0.1
  max_steps: 500
  goal_tolerance: 0.3
  randomize_obstacles: true
  robot:
    kind: unicycle
    radius: 0.2
    v_max: 0.6
    v_min: 0.0
    vy_max: 0.4
    w_max: 1.5
    a_max: 1.5
    alpha_max: 4.0
  lidar:
    preset: ''
    num_beams: 360
    fov: 6.283185307179586
    range_min: 0.15
    range_max: 12.0
    noise_std: 0.0
    noise_rel: 0.0
    dropout: 0.0
  world:
    map: apartment
    resolution: 0.05
    num_squares: 2
    square_size:
    - 0.3
    - 0.7
    num_segments: 4
    segment_length:
    - 0.5
    - 1.5
    obstacle_gap: 0.6
    start_goal_min_distance: 3.0
    spawn_clearance: 0.15
    detour_goals: 0.5
    detour_candidates: 8
  pedestrians:
    count: 4
    orca_fraction: 0.5
    radius: 0.25
    preferred_speed: 0.8
    speed_std: 0.15
    speed_range:
    - 0.4
    - 1.3
    see_robot: true
    orca_robot_margin: 0.3
    goal_tolerance: 0.4
    goal_timeout: 30.0
    spawn_distance: 1.5
    personal_space: 0.5
    sfm:
      tau: 0.5
      ped_strength: 8.0
      ped_range: 0.3
      anisotropy: 0.35
      obstacle_strength: 10.0
      obstacle_range: 0.2
      max_speed_factor: 1.3
      side_bias: 0.3
      arrival_radius: 0.5
      ped_cutoff: 2.0
      obstacle_cutoff: 1.5
      max_substep: 0.05
    orca:
      time_horizon: 2.0
      time_horizon_obst: 1.0
      neighbor_dist: 3.0
      max_neighbors: 10
  task:
    via_radius: 0.5
    via_reach: 0.25
    follow_band:
    - 0.8
    - 1.5
    follow_distance: 1.1
    follow_success_fraction: 0.6
    vip_arrival: 0.6
    guide_near: 1.2
    guide_far: 2.5
    vip_follow_range: 2.0
    guide_arrival: 1.5
  constraints:
    probability: 0.8
    potential_obstacles:
    - 0
    - 2
    potential_obstacle_size:
    - 0.4
    - 1.2
    safety_zones:
    - 0
    - 2
    safety_margin:
    - 0.2
    - 0.6
    via_points:
    - 0
    - 2
  reward:
    success: 10.0
    collision: -10.0
    progress: 1.0
    step: -0.01
    timeout: 0.0
    hazard: -0.5
    waypoint: 1.0
    proximity: 0.0
    proximity_margin: 0.25
    discomfort: 0.0
    progress_metric: geodesic
  observation:
    types:
      scan:
        sectors: 90
      goal:
        max_distance: 12.0
      path:
        lookahead: 0.6
        max_distance: 20.0
        line_of_sight: true
      velocity: {}
    flatten: false
  render:
    pixels_per_metre: 50.0
    ray_stride: 6
    trail: true
total_steps: 300000
n_envs: 2
vec_env: dummy
seed: 2
torch_threads: 1
checkpoint_every: 25000
eval_every: 25000
eval_episodes: 20
eval_seed: 100000
demo_steps: 0
curriculum: []
init_from: runs/sac-curriculum/checkpoints/model_400000_steps.zip
out_dir: runs
run_name: sac-los
sac:
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  learning_starts: 2000
  ent_coef: auto
  net_arch:
  - 256
  - 256
  extractor: mlp
