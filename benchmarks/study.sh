#!/usr/bin/env bash
# The reproduction study of docs/results.md: the paper's full experiment on 5 seeds with each drag
# reading, then `aquaevo analyze` of every elite and the summary figures.
# Usage: bash benchmarks/study.sh [OUT_DIR]   (default runs/study; about 30 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/study}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
mkdir -p "$out"
for drag in pressure projected; do
  printf '[water]\ndrag = "%s"\n' "$drag" > "$out/$drag.toml"
  for seed in 0 1 2 3 4; do
    run="$out/$drag-seed$seed"
    if [[ -f "$run/history.csv" && -f "$run/checkpoint.npz" ]]; then
      "$bin" evolve --resume "$run" --quiet
    else
      "$bin" evolve --config "$out/$drag.toml" --seed "$seed" --out "$run" --quiet
    fi
  done
done
for run in "$out"/*-seed*/; do
  "$bin" analyze "$run" --json > "$run/analysis.json"
done
"$py" benchmarks/study_summary.py "$out"
