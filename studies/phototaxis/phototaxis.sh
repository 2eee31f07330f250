#!/usr/bin/env bash
# The phototaxis study of studies/phototaxis/README.md: the recipe examples/phototaxis.toml, seeds 0-2, as one
# `aquaevo sweep` (finished runs kept, unfinished ones resumed; each run also gets analysis.json,
# the convergence check on the task's light); then `aquaevo phototaxis --json` of every elite (32
# held-out lights, the default held-out seed), the tables (the held-out test at dt/2 and dt/4
# too), the figures and their JSON in studies/phototaxis/, and the envelope (128 more
# lights, farther and steeper ones: studies/phototaxis/phototaxis_envelope.py). The earlier studies (the
# fish's on seeds 0-4 with the flatfish beside it, the shark's network) ran it with their recipe
# of the time: SEEDS=0-4 FLATFISH_SEEDS=0 FIGURES=studies/phototaxis-fish.
# Usage: bash studies/phototaxis/phototaxis.sh [OUT_DIR]   (default runs/phototaxis-cpg; SEEDS overrides, as
# a sweep SPEC, e.g. 0-4; FLATFISH_SEEDS the recipe with the flatfish, e.g. "0 1", default none;
# COMPARE: more run directories to compare; FIGURES: where the figures and JSON go)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/phototaxis-cpg}
figures=${FIGURES:-studies/phototaxis}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
"$bin" sweep --config examples/phototaxis.toml --seeds "${SEEDS:-0-2}" --out "$out" --quiet
compare=()
for seed in ${FLATFISH_SEEDS-}; do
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
for run in ${COMPARE:-}; do
  [[ -f "$run/elite.npz" ]] && compare+=("$run")
done
for run in "$out"/*-seed*/ "${compare[@]}"; do
  [[ -f "$run/phototaxis.json" && "$run/phototaxis.json" -nt "$run/elite.npz" ]] ||
    "$bin" phototaxis "$run" --json > "$run/phototaxis.json"
done
"$py" studies/phototaxis/phototaxis_summary.py "$out" --compare "${compare[@]}" \
  --figure "$figures/phototaxis.png" --json "$figures/summary.json" --finer
"$py" studies/phototaxis/phototaxis_envelope.py "$out"/*-seed*/ --json > "$figures/envelope.json"
