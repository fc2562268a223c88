# The paper's setup (shared/paper/README.md): DL-DDPG with replay noise 0.05, 10 000 training
# episodes per seed, obstacle count drawn per episode from 100-200, paper hyperparameters
# (actor 1e-4, critic 2e-4, gamma 0.99, batch 32, 100 000-transition pool, learning once full,
# 2 x 128 ReLU). Change the algorithm with --algo ddpg / --algo td3.
# examples/paper/ holds the reproduction actually run, with its documented deviations from this
# preset (a short warm-up above all: here learning starts only once the pool is full).
#   navbench train examples/paper.yaml
env:
  n_obstacles: [100, 200]
algo:
  name: dl-ddpg
  preset: paper
  noise_std: 0.05
train:
  episodes: 10000
  seeds: [0, 1, 2]
  validate_every: 500
  validation_episodes: 100
eval:
  episodes: 1000
  obstacles: [100, 150, 200]
tracking:
  experiment: paper
