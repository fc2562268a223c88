# best of study paper-dl-ddpg: trial 2, objective 0.3050
env:
  name: IndoorNav-v0
  n_obstacles:
  - 100
  - 200
  arena_size:
  - 60.0
  - 60.0
  obstacle_radius: 1.0
  lattice_pitch: 3.0
  robot_radius: 0.25
  max_speed: 2.0
  dt: 1.0
  max_accel: 1.0
  max_turn: 0.7853981633974483
  spawn_clearance: 0.5
  min_start_goal_distance: 50.0
  goal_tolerance: 1.0
  max_steps: 300
  n_rays: 12
  sensor_range: 10.0
  sensor_noise_std: 0.0
  action_fault: none
  action_fault_prob: 0.0
  reward:
    progress: 1.0
    proximity: 0.5
    proximity_distance: 1.0
    success: 100.0
    collision: 100.0
    time: 0.05
algo:
  name: dl-ddpg
  preset: paper
  noise_std: 0.13127616337880774
  actor_lr: 0.000779422611516095
  critic_lr: 0.0009197350992568115
  gamma: null
  tau: null
  batch_size: 128
  buffer_size: null
  learning_starts: 5000
  exploration_std: null
  policy_noise: null
  noise_clip: null
  policy_delay: null
  hidden: null
  updates_per_step: 2
train:
  episodes: 1200
  seeds:
  - 10
  - 11
  robots_per_agent: 8
  validate_every: 300
  validation_episodes: 100
  checkpoint_every: 20000
  threads: null
eval:
  episodes: 1000
  obstacles:
  - 100
  - 150
  - 200
  fault: none
  fault_probs:
  - 0.0
  sensor_noise:
  - 0.0
tracking:
  experiment: paper-sweep
  tracking_uri: null
  out: runs
  run_name: best-of-paper-dl-ddpg
