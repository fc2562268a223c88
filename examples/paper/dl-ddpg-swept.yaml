# DL-DDPG with the best parameters of `navbench sweep sweep.yaml --trials 6` (trial 2 of
# runs/sweeps/paper-dl-ddpg/best.yaml: replay noise 0.131, actor lr 7.79e-4, critic lr 9.20e-4),
# trained like dl-ddpg.yaml (reported seeds 0-2, 4 000 episodes).
# The environment is the paper's (100-200 obstacles drawn per episode, 50 m start-goal); the
# training setup is shared by DL-DDPG, DDPG and TD3 (ddpg.yaml, td3.yaml differ only in
# algo.name), with these documented deviations from the paper's preset (docs/background/reproduction.md, "Reproducing
# the paper"):
#   - learning starts after 5 000 transitions, not once the 100 000-transition pool is full
#     (with a full pool first, ~9 000 of the 10 000 episodes would be random driving);
#   - 8 robots per agent collect in parallel (each robot's episode counts as one episode),
#     2 updates of batch 128 per vector step (32 sampled transitions per collected one, as the
#     paper's batch 32 at one update per step), the sweep's learning rates;
#   - 4 000 training episodes per seed instead of 10 000 (the time one 2-core session allows).
#   navbench train examples/paper/dl-ddpg-swept.yaml
env:
  n_obstacles: [100, 200]
algo:
  name: dl-ddpg
  preset: paper
  noise_std: 0.13127616337880774
  learning_starts: 5000
  updates_per_step: 2
  batch_size: 128
  actor_lr: 0.000779422611516095
  critic_lr: 0.0009197350992568115
train:
  episodes: 4000
  seeds: [0, 1, 2]
  robots_per_agent: 8
  validate_every: 500
  validation_episodes: 100
eval:
  episodes: 1000
  obstacles: [100, 150, 200]
tracking:
  experiment: paper-reproduction
  run_name: dl-ddpg-swept-train
