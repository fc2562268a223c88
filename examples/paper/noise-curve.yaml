# Replay noise as the variable: DL-DDPG and DL-TD3 at noise std 0.02, 0.1 and 0.2 (the curve's
# 0 and 0.05 points are ten-seeds.yaml's DDPG / DL-DDPG and TD3 / DL-TD3, whose seeds 0-4 are
# these seeds), the shared setup (ddpg.yaml) for 10 000 episodes, seeds 0-4 per point,
# evaluated as ten-seeds.yaml.
#   navbench sweep examples/paper/noise-curve.yaml --workers 2
base: ddpg.yaml
study: paper-noise-curve
evaluate:
  - {obstacles: [100, 150, 200]}
  - {obstacles: [150], fault: runaway, fault_probs: [0.02, 0.05, 0.1, 0.2, 0.3]}
  - {obstacles: [150], fault: delay, fault_probs: [0.1, 0.2, 0.3]}
  - {obstacles: [150], sensor_noise: [0.05, 0.1, 0.2]}
set:
  tracking.experiment: paper-power
  train.episodes: 10000
  train.threads: 1
grid:
  algo.name: [dl-ddpg, dl-td3]
  algo.noise_std: [0.02, 0.1, 0.2]
  train.seeds: [[0, 1, 2, 3, 4]]
