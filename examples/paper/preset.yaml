# DL-DDPG with the paper's preset as navbench holds it (every algo: value is the preset's:
# `navbench spec show examples/paper/preset.yaml` says so), in the paper's world (100-200
# obstacles per episode), 10 000 episodes, one robot per agent.
#   navbench train examples/paper/preset.yaml
env:
  n_obstacles: [100, 200]
algo:
  name: dl-ddpg
  preset: paper
train:
  episodes: 10000
  seeds: [0, 1, 2, 3, 4]
  robots_per_agent: 1
  validate_every: 500
  validation_episodes: 100
eval:
  episodes: 1000
  obstacles: [100, 150, 200]
tracking:
  experiment: paper-power
  run_name: "{variant}-preset-train"
