#!/usr/bin/env bash
# The powered answer behind examples/paper/power/ (docs/background/reproduction.md, "Ten seeds: does replay noise help?"):
# four campaigns on the held-out scenarios of the reproduction, the two baselines on the same
# scenarios, and the report with its paired comparisons. Run from the repository root after
# `make install` (`make power` runs it). Everything goes to MLflow under runs/ (experiment
# paper-power; the campaigns' optuna studies in runs/optuna.db).
#
# It is long (about 7 hours for the first three campaigns on the 2-core project machine of
# docs/getting-started.md with two workers: the trials' duration_s in power/trials-*.csv add up
# to 14.4 worker-hours, restarts included; one 10-seed population of 10 000 episodes with its
# evaluations took about an hour beside another; about 5 more for ray-noise.yaml, whose
# points took about 1.7 hours each with their evaluations, one torch thread per worker) and
# safe to stop: run it again and each campaign skips its finished grid points and resumes a
# stopped one from its last checkpoint; the report is rebuilt from what MLflow holds.
set -euo pipefail
NB=${NAVBENCH:-.venv/bin/navbench}
HERE=examples/paper
WORKERS=${WORKERS:-2}
OUT=${OUT:-$HERE/power}

# 1. Ten seeds each of DDPG, DL-DDPG, TD3, DL-TD3 and SAC (the shared setup, 10 000 episodes);
#    DDPG and DL-DDPG with the paper's own preset (5 seeds); DL-DDPG and DL-TD3 at replay noise
#    0.02, 0.1 and 0.2 (5 seeds); DL-DDPG and DL-TD3 with replay noise on the rays only,
#    clipped, at 0.02, 0.05 and 0.1 (10 seeds, ray-noise.yaml). Each grid point is evaluated
#    when it completes.
#    Each campaign's trials table (state, duration_s, MLflow run) is kept beside the report.
mkdir -p "$OUT"
for campaign in ten-seeds paper-preset noise-curve ray-noise; do
  $NB sweep "$HERE/$campaign.yaml" --workers "$WORKERS"
  study=$(sed -n 's/^study: *//p' "$HERE/$campaign.yaml")
  cp "runs/sweeps/$study/trials.csv" "$OUT/trials-$campaign.csv"
done

# 2. The baselines on the same scenarios and conditions (once: a baseline run per condition set).
baseline() { # algo, then the condition options
  local algo=$1
  shift
  $NB evaluate --algo "$algo" --experiment paper-power --episodes 1000 -q "$@"
}
if [[ ! -f runs/paper-power-baselines.done ]]; then
  for algo in oracle reactive; do
    baseline "$algo" --obstacles 100,150,200
    baseline "$algo" --obstacles 150 --fault runaway --fault-probs 0.02,0.05,0.1,0.2,0.3
    baseline "$algo" --obstacles 150 --fault delay --fault-probs 0.1,0.2,0.3
    baseline "$algo" --obstacles 150 --sensor-noise 0.05,0.1,0.2
  done
  touch runs/paper-power-baselines.done
fi

# 3. The report: the tables (Table 4 under runaway faults), the comparisons, the episodes behind
#    them (outcomes.csv) and the figures.
pairs=(
  dl-ddpg-train:ddpg-train dl-td3-train:td3-train td3-train:ddpg-train sac-train:td3-train
  sac-train:ddpg-train
  dl-ddpg-preset-train:ddpg-preset-train ddpg-train:ddpg-preset-train
  dl-ddpg-train:dl-ddpg-preset-train td3-train:dl-ddpg-preset-train
  dl-td3-train:dl-ddpg-preset-train sac-train:dl-ddpg-preset-train
)
for base in ddpg td3; do
  for noise in 0.02 0.1 0.2; do
    pairs+=("dl-$base-noise$noise-train:$base-train")
  done
  # replay noise on the rays only, clipped (ray-noise.yaml): against no noise, and against the
  # same std on every component
  pairs+=("dl-$base-rays-clipped-train:$base-train" "dl-$base-rays-clipped-train:dl-$base-train")
  for noise in 0.02 0.1; do
    rays="dl-$base-noise$noise-rays-clipped-train"
    pairs+=("$rays:$base-train" "$rays:dl-$base-noise$noise-train")
  done
done
compare=()
for pair in "${pairs[@]}"; do
  compare+=(--compare "$pair")
done
$NB report --experiment paper-power --out "$OUT" "${compare[@]}"
