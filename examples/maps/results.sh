#!/usr/bin/env bash
# The results in examples/maps/results/ (README, "Real buildings"), as far as they go: five
# seeds of SAC trained on the goods depot, evaluated on 200 held-out scenarios there and on the
# Willow office it never trained on (clean and with sensor noise 0.1), beside the oracle and the
# reactive baseline on the same scenarios, and the report. Run from the repository root after
# `make install`; everything goes to MLflow under $RUNS (experiment maps). About 15 minutes on
# 2 cores. A stopped training continues with `navbench train --resume latest --runs $RUNS`.
set -euo pipefail
NB=${NAVBENCH:-.venv/bin/navbench}
HERE=examples/maps
OUT=${OUT:-$HERE/results}
RUNS=${RUNS:-runs}

$NB train "$HERE/sac-depot.yaml" --runs "$RUNS" -q
run=$(ls -td "$RUNS"/checkpoints/*/policies | head -1)  # the training just finished
$NB evaluate latest:sac-train --maps depot,willow --episodes 200 --sensor-noise 0,0.1 \
  --runs "$RUNS" -q
for algo in oracle reactive; do
  $NB evaluate --algo "$algo" --env-from "$HERE/sac-depot.yaml" --maps depot,willow \
    --episodes 200 --sensor-noise 0,0.1 --runs "$RUNS" -q
done
$NB report --experiment maps --runs "$RUNS" --out "$OUT"
mkdir -p "$OUT/policies"
cp "$run"/*.pt "$OUT/policies/"
