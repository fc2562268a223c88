# The paper's own settings, untouched: DDPG and DL-DDPG with navbench's paper preset (1 robot
# per agent, batch 32, one update per step, learning rates 1e-4 / 2e-4, learning once the
# 100 000-transition pool is full) for the paper's 10 000 episodes, seeds 0-4, evaluated as
# ten-seeds.yaml. What the paper's settings give in navbench's world.
#   navbench sweep examples/paper/paper-preset.yaml --workers 2
base: preset.yaml
study: paper-preset
evaluate:
  - {obstacles: [100, 150, 200]}
  - {obstacles: [150], fault: runaway, fault_probs: [0.02, 0.05, 0.1, 0.2, 0.3]}
  - {obstacles: [150], fault: delay, fault_probs: [0.1, 0.2, 0.3]}
  - {obstacles: [150], sensor_noise: [0.05, 0.1, 0.2]}
set:
  tracking.experiment: paper-power
  train.threads: 1
grid:
  algo.name: [ddpg, dl-ddpg]
  train.seeds: [[0, 1, 2, 3, 4]]
