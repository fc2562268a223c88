# The reproduction's training runs as one campaign: DL-DDPG, DDPG and TD3 x seeds 0, 1, 2, each
# grid point one training run of the shared setup (ddpg.yaml; dl-ddpg adds its replay noise
# 0.05), evaluated with the spec's eval: section when it completes. Seeds of one algorithm
# make one report row. On N machines, run the same command on each, against one optuna
# storage and one MLflow server; a finished grid point is never run again:
#   navbench sweep examples/paper/campaign.yaml --workers 2
#   navbench sweep examples/paper/campaign.yaml --storage postgresql+psycopg://... --tracking-uri http://...
#   navbench report --experiment paper-campaign
base: ddpg.yaml
study: paper-campaign
evaluate: true
set:
  tracking.experiment: paper-campaign
grid:
  algo.name: [dl-ddpg, ddpg, td3]
  train.seeds: [[0], [1], [2]]
