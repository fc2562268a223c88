#!/usr/bin/env bash
# The results in examples/maps/results/ (docs/how-to/own-map.md): five seeds each of SAC and
# TD3 trained on the goods depot and on the Willow office (sac-depot.yaml, td3-depot.yaml,
# sac-willow.yaml, td3-willow.yaml), each evaluated on 200 held-out scenarios of both maps (the
# one it trained on and the one it never saw), clean and with sensor noise 0.1, beside the
# oracle and the reactive baseline on the same scenarios, and the report. Run from the
# repository root after `make install`; everything goes to MLflow under $RUNS (experiment
# maps). Two trainings run side by side, one thread each (LANES=1: one after the other);
# about an hour on 2 cores (59 minutes for examples/maps/results/).
#
# `bash examples/maps/results.sh people` makes examples/maps/results-people/ the same way:
# SAC and TD3 trained on the depot and on the office with 4 people walking them
# (sac-depot-people.yaml, td3-depot-people.yaml, sac-willow-people.yaml, td3-willow-people.yaml),
# evaluated with 4 people on both maps (experiment maps-people).
#
# `STD=0.05 bash examples/maps/results.sh ray-noise` asks the paper's question in the Willow
# office (issue 25; docs/background/reproduction.md): SAC and TD3 against DL-SAC and DL-TD3 with
# replay noise on the rays only, clipped (algo.noise_target rays, algo.noise_clipped), at the
# std STD (the best of examples/paper/ray-noise.sh's campaign), five seeds each, trained in the
# office with 4 people (where the learners learn at all), evaluated there on the same 200
# held-out scenarios at sensor noise 0, 0.05, 0.1 and 0.2, beside the oracle and the reactive
# baseline; the report compares each DL-* with its base, paired on seeds and scenarios
# (experiment maps-ray-noise, examples/maps/results-ray-noise/).
#
# Safe to stop: run it again and it skips what is finished and resumes a stopped training from
# its last checkpoint (navbench train --resume latest:<run name>).
set -euo pipefail
NB=${NAVBENCH:-.venv/bin/navbench}
HERE=examples/maps
SET=${1:-plain}
case $SET in
plain)
  EXPERIMENT=maps BASELINE_SPEC=sac-depot DEFAULT_OUT=$HERE/results
  MAPS=depot,willow NOISE=0,0.1 MARKS=maps
  SAC_LANE=(sac-depot sac-depot-train sac-willow sac-willow-train)
  TD3_LANE=(td3-depot td3-depot-train td3-willow td3-willow-train)
  ;;
people)
  EXPERIMENT=maps-people BASELINE_SPEC=sac-depot-people DEFAULT_OUT=$HERE/results-people
  MAPS=depot,willow NOISE=0,0.1 MARKS=maps
  SAC_LANE=(sac-depot-people sac-depot-people-train sac-willow-people sac-willow-people-train)
  TD3_LANE=(td3-depot-people td3-depot-people-train td3-willow-people td3-willow-people-train)
  ;;
ray-noise)
  [[ -n ${STD:-} ]] || { echo "results.sh ray-noise: set STD to the replay noise std, e.g. STD=0.05" >&2; exit 2; }
  EXPERIMENT=maps-ray-noise BASELINE_SPEC=sac-willow-people DEFAULT_OUT=$HERE/results-ray-noise
  MAPS=willow NOISE=0,0.05,0.1,0.2 MARKS=maps-ray-noise
  STD=$(printf %g "$STD")
  RAYS=(--noise-std "$STD" --set algo.noise_target=rays --set algo.noise_clipped=true)
  NOISY=-noise$STD-rays-clipped
  [[ $STD == 0.05 ]] && NOISY=-rays-clipped # the DL-* default std: run names leave it out
  SAC_LANE=(sac-willow-people sac-willow-people-train
    sac-willow-people "dl-sac$NOISY-willow-people-train")
  TD3_LANE=(td3-willow-people td3-willow-people-train
    td3-willow-people "dl-td3$NOISY-willow-people-train")
  ;;
*)
  echo "usage: results.sh [plain|people|ray-noise]" >&2
  exit 2
  ;;
esac
OUT=${OUT:-$DEFAULT_OUT}
RUNS=${RUNS:-runs}
LANES=${LANES:-2}
mkdir -p "$RUNS"

# train SPEC NAME (a DL-* name: with the ray-noise settings, in the set's experiment), then
# evaluate it; marks in $RUNS say how far it got
train_and_evaluate() {
  local spec=$1 name=$2 mark="$RUNS/$MARKS-$2" args=(--runs "$RUNS" --set train.threads=1)
  [[ $EXPERIMENT == maps-ray-noise ]] && args+=(--set "tracking.experiment=$EXPERIMENT")
  if [[ $name == dl-* ]]; then # dl-sac-noise..., dl-td3-noise...
    local base=${name#dl-}
    args+=(--algo "dl-${base%%-*}" "${RAYS[@]}")
  fi
  [[ -f $mark.done ]] && return
  if [[ -f $mark.started ]]; then
    $NB train --runs "$RUNS" --resume "latest:$name" -q # the run keeps its stored spec
  else
    touch "$mark.started"
    $NB train "$spec" "${args[@]}" -q
  fi
  $NB evaluate "latest:$name" --maps $MAPS --episodes 200 --sensor-noise $NOISE --runs "$RUNS" -q
  touch "$mark.done"
}

lane() { # pairs of spec and run name, one after the other
  while (($#)); do
    train_and_evaluate "$HERE/$1.yaml" "$2"
    shift 2
  done
}

if ((LANES > 1)); then
  lane "${SAC_LANE[@]}" &
  sac=$!
  lane "${TD3_LANE[@]}" &
  td3=$!
  wait $sac
  wait $td3
else
  lane "${SAC_LANE[@]}" "${TD3_LANE[@]}"
fi

if [[ ! -f $RUNS/$EXPERIMENT-baselines.done ]]; then
  for algo in oracle reactive; do
    $NB evaluate --algo "$algo" --env-from "$HERE/$BASELINE_SPEC.yaml" --maps $MAPS \
      --experiment "$EXPERIMENT" \
      --episodes 200 --sensor-noise $NOISE --runs "$RUNS" -q
  done
  touch "$RUNS/$EXPERIMENT-baselines.done"
fi

compare=()
if [[ $EXPERIMENT == maps-ray-noise ]]; then # each DL-* against its base, paired
  compare=(--compare "${SAC_LANE[3]}:${SAC_LANE[1]}" --compare "${TD3_LANE[3]}:${TD3_LANE[1]}")
fi
$NB report --experiment "$EXPERIMENT" --runs "$RUNS" --out "$OUT" ${compare[@]+"${compare[@]}"}
# each training's policies, by run name (policies/<run name>/<algo>_seed<k>.pt)
PY=${PYTHON:-.venv/bin/python}
for name in "${SAC_LANE[@]:1:1}" "${SAC_LANE[@]:3:1}" "${TD3_LANE[@]:1:1}" "${TD3_LANE[@]:3:1}"; do
  run=$($PY -c 'import sys
from pathlib import Path
from navbench.tracking import Tracker
from navbench.training.stored_runs import resolve_latest
out = Path(sys.argv[1])
print(resolve_latest(Tracker.connect(None, out, create=False), "latest:" + sys.argv[2], out=out))
' "$RUNS" "$name")
  mkdir -p "$OUT/policies/$name"
  cp "$RUNS/checkpoints/$run/policies/"*.pt "$OUT/policies/$name/"
done
