# The paper's question with ten seeds: DDPG, DL-DDPG (0.05), TD3, DL-TD3 (0.05) and SAC, each
# trained with the reproduction's shared setup (ddpg.yaml) for the paper's 10 000 episodes,
# seeds 0-9 as one population per algorithm (one grid point: its ten agents learn side by
# side, with the numbers each would have alone). Every complete trial is evaluated on the
# held-out scenarios, 1 000 episodes per condition: clean at 100 / 150 / 200 obstacles, and at
# 150 obstacles under runaway faults, delay faults and sensor noise (the report's tables and
# comparisons; power.sh runs this with the other two campaigns).
#   navbench sweep examples/paper/ten-seeds.yaml --workers 2
#   navbench report --experiment paper-power --compare dl-ddpg-train:ddpg-train   (power.sh: every pair)
base: ddpg.yaml
study: paper-ten-seeds
evaluate: &evaluations
  - {obstacles: [100, 150, 200]}
  - {obstacles: [150], fault: runaway, fault_probs: [0.02, 0.05, 0.1, 0.2, 0.3]}
  - {obstacles: [150], fault: delay, fault_probs: [0.1, 0.2, 0.3]}
  - {obstacles: [150], sensor_noise: [0.05, 0.1, 0.2]}
set:
  tracking.experiment: paper-power
  train.episodes: 10000
  train.threads: 1  # two workers on this 2-core machine: one thread each
grid:
  algo.name: [ddpg, dl-ddpg, td3, dl-td3, sac]
  train.seeds: [[0, 1, 2, 3, 4, 5, 6, 7, 8, 9]]
