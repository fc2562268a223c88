# Tune DL-DDPG's replay noise and learning rates on the reproduction's setup (dl-ddpg.yaml),
# with short trials (1 200 episodes) on tuning seeds 10 and 11, disjoint from the reported
# seeds 0-2 and, as always, from the held-out evaluation scenarios.
#   navbench sweep examples/paper/sweep.yaml --trials 6
base: dl-ddpg.yaml
episodes: 1200
study: paper-dl-ddpg
sampler_seed: 0
n_startup_trials: 4
prune: true
set:
  train.seeds: [10, 11]
  train.validate_every: 300
  tracking.experiment: paper-sweep
space:
  algo.noise_std: {type: float, low: 0.0, high: 0.3}
  algo.actor_lr: {type: float, low: 1.0e-4, high: 1.0e-3, log: true}
  algo.critic_lr: {type: float, low: 1.0e-4, high: 1.0e-3, log: true}
