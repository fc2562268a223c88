# Tune DL-DDPG on the quick setting: replay noise, learning rates and the proximity penalty.
#   navbench sweep examples/sweep.yaml --trials 40 --workers 2
base: quick.yaml
episodes: 1000            # training episodes per trial (the budget)
study: quick-dl-ddpg
sampler_seed: 0
n_startup_trials: 5
prune: true
space:
  algo.noise_std: {type: float, low: 0.0, high: 0.2}
  algo.actor_lr: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
  algo.critic_lr: {type: float, low: 1.0e-4, high: 3.0e-3, log: true}
  env.reward.proximity: {type: float, low: 0.0, high: 1.0}
