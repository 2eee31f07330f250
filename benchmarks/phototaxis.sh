#!/usr/bin/env bash
# The phototaxis study of docs/phototaxis.md: the recipe examples/phototaxis.toml, seeds 0-4, as one
# `aquaevo sweep` (finished runs kept, unfinished ones resumed; each run also gets analysis.json,
# the convergence check on the task's light); the same recipe with the flatfish (`--creature
# flatfish`, seed 0) for comparison; then `aquaevo phototaxis --json` of every elite (32 held-out
# lights, the default held-out seed) and the tables (the held-out test at dt/2 and dt/4 too), the
# figure and its JSON, with the seed-0 flatfish of the reproduction study (one light straight
# ahead) beside them.
# Usage: bash benchmarks/phototaxis.sh [OUT_DIR]   (default runs/phototaxis; SEEDS overrides, as a
# sweep SPEC, e.g. 0-4; FLATFISH_SEEDS the flatfish's, e.g. "0 1", empty for none; COMPARE: more
# run directories to compare, default runs/swimmers/flatfish-seed0 when it exists)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/phototaxis}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
"$bin" sweep --config examples/phototaxis.toml --seeds "${SEEDS:-0-4}" --out "$out" --quiet
compare=()
for seed in ${FLATFISH_SEEDS-0}; do
  run="$out-flatfish/flatfish-seed$seed"
  if [[ -f "$run/history.csv" && -f "$run/checkpoint.npz" ]]; then
    "$bin" evolve --resume "$run" --quiet
  else
    "$bin" evolve --config examples/phototaxis.toml --creature flatfish --seed "$seed" \
      --out "$run" --quiet
  fi
  [[ -f "$run/analysis.json" && "$run/analysis.json" -nt "$run/elite.npz" ]] ||
    "$bin" analyze "$run" --json > "$run/analysis.json"
  compare+=("$run")
done
for run in ${COMPARE:-runs/swimmers/flatfish-seed0}; do
  [[ -f "$run/elite.npz" ]] && compare+=("$run")
done
for run in "$out"/*-seed*/ "${compare[@]}"; do
  [[ -f "$run/phototaxis.json" && "$run/phototaxis.json" -nt "$run/elite.npz" ]] ||
    "$bin" phototaxis "$run" --json > "$run/phototaxis.json"
done
"$py" benchmarks/phototaxis_summary.py "$out" --compare "${compare[@]}" \
  --figure docs/figures/phototaxis.png --json docs/figures/phototaxis.json --finer
