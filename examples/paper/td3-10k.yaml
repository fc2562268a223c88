# TD3, trained for the paper's full 10 000 episodes per seed.
# The environment is the paper's (100-200 obstacles drawn per episode, 50 m start-goal); the
# training setup is shared by DL-DDPG, DDPG and TD3 (ddpg.yaml, td3.yaml differ only in
# algo.name), with these documented deviations from the paper's preset (docs/background/reproduction.md, "Reproducing
# the paper"):
#   - learning starts after 5 000 transitions, not once the 100 000-transition pool is full
#     (with a full pool first, ~9 000 of the 10 000 episodes would be random driving);
#   - 8 robots per agent collect in parallel (each robot's episode counts as one episode),
#     2 updates of batch 128 per vector step (32 sampled transitions per collected one, as the
#     paper's batch 32 at one update per step), learning rates 3e-4 for actor and critic;
#   - the paper's 10 000 episodes here (this file is td3.yaml trained 2.5 times longer:
#     how much closer to the oracle does the best 4 000-episode agent get?).
#   navbench train examples/paper/td3-10k.yaml
env:
  n_obstacles: [100, 200]
algo:
  name: td3
  preset: paper
  learning_starts: 5000
  updates_per_step: 2
  batch_size: 128
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
train:
  episodes: 10000
  seeds: [0, 1, 2]
  robots_per_agent: 8
  validate_every: 500
  validation_episodes: 100
eval:
  episodes: 1000
  obstacles: [100, 150, 200]
tracking:
  experiment: paper-reproduction
  run_name: td3-10k-train
