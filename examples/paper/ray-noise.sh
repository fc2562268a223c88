#!/usr/bin/env bash
# The strongest objection to the answer, tested (docs/background/reproduction.md, "Ten seeds: does replay noise help?"):
# DL-DDPG and DL-TD3 with replay noise on the 12 rays only, clipped to [0, 1] like test-time
# sensor noise, at std 0.02, 0.05 and 0.1, ten seeds each (ray-noise.yaml), then compared with
# the committed rows of examples/paper/power/ (DDPG, TD3 and the full-noise DL-* rows, same
# seeds, same held-out scenarios) from the committed outcomes.csv, so a fresh clone needs only
# this campaign, not power.sh's others. Run from the repository root after `make install`.
# Everything goes to MLflow under runs/ (experiment paper-power); the comparisons, retention
# and figures to $OUT (default examples/paper/power/ray-noise/).
#
# Long (six populations of ten agents, 10 000 episodes each; on 2 cores with two workers of
# one torch thread each, DL-DDPG at 0.02 trained in 1 h 33 min, part of it beside a test run:
# about five hours in all) and safe to stop: run it again and the campaign skips its finished
# grid points and resumes a stopped one from its last checkpoint (stop it with Ctrl-C or
# SIGTERM: its trainings checkpoint first).
set -euo pipefail
NB=${NAVBENCH:-.venv/bin/navbench}
HERE=examples/paper
WORKERS=${WORKERS:-2}
OUT=${OUT:-$HERE/power/ray-noise}
RUNS=${RUNS:-runs}

$NB sweep "$HERE/ray-noise.yaml" --workers "$WORKERS" --runs "$RUNS"
mkdir -p "$OUT"
cp "$RUNS/sweeps/paper-ray-noise/trials.csv" "$OUT/trials-ray-noise.csv"

# the new rows' own report (tables, their episodes in outcomes.csv), then every comparison
# against the committed rows, from both outcomes files
$NB report --experiment paper-power --runs "$RUNS" --out "$OUT/rows" \
  --compare dl-ddpg-rays-clipped-train:dl-td3-rays-clipped-train
pairs=()
for base in ddpg td3; do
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
$NB report --outcomes "$HERE/power/outcomes.csv" --outcomes "$OUT/rows/outcomes.csv" \
  --out "$OUT" "${compare[@]}"
