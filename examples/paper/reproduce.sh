#!/usr/bin/env bash
# The exact commands behind examples/paper/ (docs/background/reproduction.md, "Reproducing the paper"). Run from the
# repository root after `make install`; everything is recorded in MLflow under runs/ (experiment
# paper-reproduction; the sweep in paper-sweep). On the 2-core project machine of docs/getting-started.md this took
# about two hours. Every run is deterministic given its spec (checked: a run's
# numbers do not depend on what runs beside it), so the order and overlap below only set the
# wall time.
# An interrupted training continues with `navbench train --resume RUN_ID` (the id is printed at
# the start); an interrupted sweep by re-running the same sweep command.
set -euo pipefail
NB=${NAVBENCH:-.venv/bin/navbench}
HERE=examples/paper
LOGS=runs/paper-logs
EVAL=runs/paper-evaluation
mkdir -p "$LOGS" "$EVAL"

# 1. DL-DDPG (replay noise 0.05) and DDPG, 3 seeds x 4 000 episodes each, and a sweep of
#    DL-DDPG's replay noise and learning rates on tuning seeds 10-11, side by side.
$NB train $HERE/dl-ddpg.yaml >"$LOGS/dl-ddpg.log" 2>&1 &
first=($!)
$NB train $HERE/ddpg.yaml >"$LOGS/ddpg.log" 2>&1 &
first+=($!)
$NB sweep $HERE/sweep.yaml --trials 6 >"$LOGS/sweep.log" 2>&1 &
first+=($!)
# ... and DL-DDPG for the paper's full 10 000 episodes (same seeds: its first 4 000 episodes
# are dl-ddpg.yaml's, step for step); it runs on through step 2.
$NB train $HERE/dl-ddpg-10k.yaml >"$LOGS/dl-ddpg-10k.log" 2>&1 &
wait "${first[@]}"

# 2. TD3, and DL-DDPG with the sweep's best parameters (dl-ddpg-swept.yaml copies them from
#    runs/sweeps/paper-dl-ddpg/best.yaml onto dl-ddpg.yaml, seeds 0-2 and 4 000 episodes).
$NB train $HERE/td3.yaml >"$LOGS/td3.log" 2>&1 &
second=($!)
$NB train $HERE/dl-ddpg-swept.yaml >"$LOGS/dl-ddpg-swept.log" 2>&1 &
second+=($!)
wait "${second[@]}"
# ... then TD3 (the best learner at 4 000 episodes) for 10 000 episodes, same seeds.
$NB train $HERE/td3-10k.yaml >"$LOGS/td3-10k.log" 2>&1
wait # the 10 000-episode DL-DDPG too

# 3. Evaluation on the held-out scenarios, 1 000 episodes per condition: Tables 2-3 (100, 150
#    and 200 obstacles, with SPL), Table 4 (150 obstacles, runaway and delay faults) and the
#    sensor-noise robustness table (150 obstacles); then the two baselines on the same scenarios.
evaluate_all() { # name, then what to evaluate (a run, or --algo X --experiment E)
  local name=$1
  shift
  $NB evaluate "$@" -q --obstacles 100,150,200 --out "$EVAL/$name/clean"
  $NB evaluate "$@" -q --obstacles 150 --fault runaway --fault-prob 0.02,0.05,0.1,0.2,0.3 \
    --no-spl --out "$EVAL/$name/runaway"
  $NB evaluate "$@" -q --obstacles 150 --fault delay --fault-prob 0.1,0.2,0.3 \
    --no-spl --out "$EVAL/$name/delay"
  $NB evaluate "$@" -q --obstacles 150 --sensor-noise 0.05,0.1,0.2 \
    --no-spl --out "$EVAL/$name/noise"
}
for name in dl-ddpg ddpg td3 dl-ddpg-swept dl-ddpg-10k td3-10k; do
  evaluate_all "$name" "latest:$name-train" --episodes 1000
done
for algo in oracle reactive; do
  evaluate_all "$algo" --algo "$algo" --experiment paper-reproduction --episodes 1000
done

# 4. The report (Table 4 under runaway faults, the paper's name; the delay table beside it),
#    the evaluation summaries and the trained policies, into examples/paper/.
$NB report --experiment paper-reproduction --fault runaway --out $HERE/report
$NB report --experiment paper-reproduction --fault delay --no-figures --out $HERE/report/delay
for name in dl-ddpg ddpg td3 dl-ddpg-swept dl-ddpg-10k td3-10k oracle reactive; do
  for part in clean runaway delay noise; do
    mkdir -p "$HERE/evaluation/$name"
    cp "$EVAL/$name/$part/summary.csv" "$HERE/evaluation/$name/$part.csv"
  done
done
mkdir -p $HERE/sweep
cp runs/sweeps/paper-dl-ddpg/{best.yaml,trials.md,trials.csv} $HERE/sweep/
mkdir -p $HERE/policies
for name in dl-ddpg ddpg td3 dl-ddpg-swept dl-ddpg-10k td3-10k; do
  for policy in $(sed -n 's/^policy: //p' "$LOGS/$name.log"); do
    cp "$policy" "$HERE/policies/${name}_${policy##*_}" # <algo>_seed<k>.pt -> <name>_seed<k>.pt
  done
done
