# A run that trains in a couple of minutes on a laptop CPU and learns something: a small room
# with few cylinders and a nearby goal, 8 robots per agent, faster learning rates.
#   navbench train examples/quick.yaml
env:
  arena_size: [24.0, 24.0]
  n_obstacles: [0, 12]
  min_start_goal_distance: 10.0
  max_steps: 60
algo:
  name: dl-ddpg
  noise_std: 0.05
  learning_starts: 2000
  updates_per_step: 4
  batch_size: 128
  buffer_size: 50000
  actor_lr: 0.001
  critic_lr: 0.001
  hidden: [64, 64]
train:
  episodes: 2500
  seeds: [0]
  robots_per_agent: 8
  validate_every: 500
  validation_episodes: 100
  checkpoint_every: 2000
eval:
  episodes: 200
  obstacles: [0, 6, 12]
tracking:
  experiment: quick
