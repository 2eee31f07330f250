#!/usr/bin/env bash
# The phototaxis study of docs/phototaxis.md: the recipe examples/phototaxis.toml, seeds 0-4, as one
# `aquaevo sweep` (finished runs kept, unfinished ones resumed; each run also gets analysis.json,
# the convergence check on the task's light), then `aquaevo phototaxis --json` of every elite (32
# held-out lights, the default held-out seed) and the tables, the figure and its JSON, with the
# flatfish elites of the body-plan study (benchmarks/swimmers.sh, one light) for comparison.
# Usage: bash benchmarks/phototaxis.sh [OUT_DIR]   (default runs/phototaxis; SEEDS overrides, as a
# sweep SPEC, e.g. 0-4; COMPARE: the run directories compared, default runs/swimmers/flatfish-seed*)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/phototaxis}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
"$bin" sweep --config examples/phototaxis.toml --seeds "${SEEDS:-0-4}" --out "$out" --quiet
for run in "$out"/*-seed*/; do
  [[ -f "$run/phototaxis.json" && "$run/phototaxis.json" -nt "$run/elite.npz" ]] ||
    "$bin" phototaxis "$run" --json > "$run/phototaxis.json"
done
compare=()
for run in ${COMPARE:-runs/swimmers/flatfish-seed*}; do
  [[ -f "$run/elite.npz" ]] && compare+=("$run")
done
"$py" benchmarks/phototaxis_summary.py "$out" --compare "${compare[@]}" \
  --figure docs/figures/phototaxis.png --json docs/figures/phototaxis.json
