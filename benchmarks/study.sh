#!/usr/bin/env bash
# The reproduction study of docs/results.md: the paper's full experiment with each drag reading
# (pressure on seeds 0-9, projected on seeds 0-4), then `aquaevo analyze` of every elite and the
# summary figures. Unfinished runs resume when the script is run again.
# Usage: bash benchmarks/study.sh [OUT_DIR]   (default runs/study)
# PRESSURE_SEEDS / PROJECTED_SEEDS override the seed lists.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/study}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
mkdir -p "$out"
declare -A seeds=([pressure]="${PRESSURE_SEEDS:-0 1 2 3 4 5 6 7 8 9}"
                  [projected]="${PROJECTED_SEEDS:-0 1 2 3 4}")
for drag in pressure projected; do
  printf '[water]\ndrag = "%s"\n' "$drag" > "$out/$drag.toml"
  for seed in ${seeds[$drag]}; do
    run="$out/$drag-seed$seed"
    if [[ -f "$run/history.csv" && -f "$run/checkpoint.npz" ]]; then
      "$bin" evolve --resume "$run" --quiet
    else
      "$bin" evolve --config "$out/$drag.toml" --seed "$seed" --out "$run" --quiet
    fi
  done
done
for run in "$out"/*-seed*/; do
  [[ -f "$run/analysis.json" && "$run/analysis.json" -nt "$run/elite.npz" ]] ||
    "$bin" analyze "$run" --json > "$run/analysis.json"
done
"$py" benchmarks/study_summary.py "$out"
