# Five seeds of SAC on the Willow Garage office (navbench/data/maps/willow, 58 x 53 m) with
# 4 people walking it, sac-depot.yaml's settings, for the results in examples/maps/.
# The map world's own defaults (a delivery robot: 1 m/s, dt 0.5 s, a 5 m lidar) apply.
#   navbench train examples/maps/sac-willow-people.yaml
#   navbench evaluate latest
env:
  name: navbench/IndoorNavMap-v0
  map: willow
  n_pedestrians: 4
algo:
  name: sac
  learning_starts: 4000
  updates_per_step: 2
  batch_size: 128
  buffer_size: 100000
  actor_lr: 0.001
  critic_lr: 0.001
  hidden: [64, 64]
train:
  episodes: 3000
  seeds: [0, 1, 2, 3, 4]
  robots_per_agent: 8
  validate_every: 500
  validation_episodes: 100
  checkpoint_every: 4000
eval:
  episodes: 200
  sensor_noise: [0.0, 0.1]
tracking:
  experiment: maps-people
  run_name: "{variant}-willow-people-train"
