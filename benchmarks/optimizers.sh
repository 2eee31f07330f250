#!/usr/bin/env bash
# The optimizer comparison of docs/optimizers.md: every optimizer of benchmarks/optimizers/*.toml
# (each sets only [optimizer], its kind's section and run.generations: the GA's full budget,
# 7,505 evaluations, rounded up to whole generations) on the paper's task, seeds 0-4, one run
# after another; then the table and the figure. Unfinished runs resume when run again.
# Usage: bash benchmarks/optimizers.sh [OUT_DIR]   (default runs/optimizers; NAMES, SEEDS override)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/optimizers}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
mkdir -p "$out"
for seed in ${SEEDS:-0 1 2 3 4}; do
  for name in ${NAMES:-ga tpde sep-cmaes cmaes sep-cmaes-best}; do
    run="$out/$name-seed$seed"
    if [[ -f "$run/history.csv" && -f "$run/checkpoint.npz" ]]; then
      "$bin" evolve --resume "$run" --quiet
    else
      "$bin" evolve --config "benchmarks/optimizers/$name.toml" --seed "$seed" --out "$run" \
        --quiet --force
    fi
  done
done
"$py" benchmarks/optimizers_summary.py "$out" --figure docs/figures/optimizers.png
