#!/usr/bin/env bash
# Fixture of the report's browser test: a small pipeline work folder made by the real dexpbd
# commands, as the Makefile's demo target does (synthesised spoon-lift demonstrations, import,
# learn, relax, plan, execute), with smaller budgets so that it stays short.
#   make_workdir.sh DEXPBD WORKDIR DATASETS
set -euo pipefail
DEXPBD=$1
W=$2
DATASETS=$3
SCENE="$DATASETS/scenes/spoon_lift_synth.json"
rm -rf "$W"
mkdir -p "$W"
t0=$(date +%s)
run() {
  local name=$1
  shift
  echo "[$(($(date +%s) - t0)) s] dexpbd $name"
  "$DEXPBD" "$name" "$@" > "$W/$name.log" 2>&1 || {
    local rc=$?
    echo "dexpbd $name: exit code $rc"
    tail -5 "$W/$name.log"
    return "$rc"
  }
}
# Three demonstrations: few enough to stay short, enough for the plan below.
run synth --task spoon-lift --demos 3 --seed 1 -o "$W/raw" --report "$W/synth_report.json" \
  --datasets "$DATASETS"
run import "$W"/raw/* -o "$W/demos" --report "$W/import_report.json" --datasets "$DATASETS"
# (`--hands right` would learn 10x faster, but it segments differently and the plan below then
# finds no goal for the right wrist's box.)
run learn "$W/demos" -o "$W/strategy.json" --report "$W/learn_report.json" \
  --datasets "$DATASETS"
run relax "$W/strategy.json" -o "$W/relaxed.json" --report "$W/relax_report.json" \
  --samples 2000 --robot-samples 20000 --datasets "$DATASETS"
# The plan may fail (exit 1: no plan, e.g. when the synthesised demonstrations and the scene
# disagree): the report must show that too. Execution then has nothing to run; the browser
# test checks the demonstration replay instead of the simulated one.
planned=1
run plan "$W/relaxed.json" --scene "$SCENE" \
  --select '^contact|^(position|orientation)\(right/wrist, spoon/com\)/box' --last-arc 1 \
  --time-limit 30 -o "$W/plan.json" --report "$W/plan_report.json" --datasets "$DATASETS" || {
  rc=$?
  [ "$rc" -eq 1 ] || exit "$rc"
  planned=0
  echo "no plan (exit 1): execution skipped"
}
# Exit 1 is the expected validation failure of the demo (docs/simulation.md): the files are
# written either way.
if [ "$planned" -eq 1 ]; then
  run execute "$W/plan.json" --graph "$W/relaxed.json" --scene "$SCENE" --max-attempts 1 \
    --record-every 10 -o "$W/run" --report "$W/execute_report.json" --datasets "$DATASETS" || {
    rc=$?
    [ "$rc" -eq 1 ] || exit "$rc"
  }
fi
echo "[$(($(date +%s) - t0)) s] work folder $W ready"
