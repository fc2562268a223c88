# The strongest objection to the answer, tested: replay noise on the range readings only,
# clipped to [0, 1] as test-time sensor noise is (algo.noise_target rays, algo.noise_clipped),
# not on all 16 components unclipped (ten-seeds.yaml's DL-DDPG / DL-TD3, the paper's literal
# reading). DL-DDPG and DL-TD3 at std 0.02, 0.05 and 0.1, seeds 0-9 (ten-seeds.yaml's seeds:
# paired against its DDPG and TD3 on the same held-out scenarios), the shared setup
# (ddpg.yaml) for 10 000 episodes, evaluated as ten-seeds.yaml. Runs are named
# dl-ddpg-noise0.02-rays-clipped-train and so on.
#   navbench sweep examples/paper/ray-noise.yaml --workers 2
base: ddpg.yaml
study: paper-ray-noise
evaluate:
  - {obstacles: [100, 150, 200]}
  - {obstacles: [150], fault: runaway, fault_probs: [0.02, 0.05, 0.1, 0.2, 0.3]}
  - {obstacles: [150], fault: delay, fault_probs: [0.1, 0.2, 0.3]}
  - {obstacles: [150], sensor_noise: [0.05, 0.1, 0.2]}
set:
  tracking.experiment: paper-power
  train.episodes: 10000
  train.threads: 1
  train.checkpoint_every: 5000  # 20 000 steps were ~50 CPU-minutes here: a stop lost that much
  algo.noise_target: rays
  algo.noise_clipped: true
grid:
  algo.name: [dl-ddpg, dl-td3]
  algo.noise_std: [0.02, 0.05, 0.1]
  train.seeds: [[0, 1, 2, 3, 4, 5, 6, 7, 8, 9]]
