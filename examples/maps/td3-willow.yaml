# Five seeds of TD3 on the Willow Garage office (navbench/data/maps/willow, 58 x 53 m), with
# sac-depot.yaml's settings, for the results in examples/maps/.
# One change from the paper preset: exploration noise 0.3, not 0.1, as td3-depot.yaml (on the
# depot TD3 learned to stand still at 0.1 and at 0.5). In the office it still does: every seed
# of these results times out in every held-out episode (docs/how-to/own-map.md).
#   navbench train examples/maps/td3-willow.yaml
#   navbench evaluate latest
env:
  name: navbench/IndoorNavMap-v0
  map: willow
algo:
  name: td3
  learning_starts: 4000
  updates_per_step: 2
  batch_size: 128
  buffer_size: 100000
  actor_lr: 0.001
  critic_lr: 0.001
  hidden: [64, 64]
  exploration_std: 0.3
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
  experiment: maps
  run_name: "{variant}-willow-train"
