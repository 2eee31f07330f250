#!/usr/bin/env bash
# The optimizer comparison of studies/optimizers/README.md: every optimizer of studies/optimizers/configs/*.toml
# (each sets only [optimizer], its kind's section and run.generations: the GA's full budget,
# 7,505 evaluations, rounded up to whole generations) on the paper's task, seeds 0-4, as one
# `aquaevo sweep` (finished runs kept, unfinished ones resumed); then the table and the figure.
# Usage: bash studies/optimizers/optimizers.sh [OUT_DIR]   (default runs/optimizers; NAMES, SEEDS override,
# SEEDS as a sweep SPEC, e.g. 0-4)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/optimizers}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
configs=()
for name in ${NAMES:-ga tpde sep-cmaes cmaes sep-cmaes-best}; do
  configs+=(--config "studies/optimizers/configs/$name.toml")
done
"$bin" sweep "${configs[@]}" --seeds "${SEEDS:-0-4}" --out "$out" --quiet
"$py" studies/optimizers/optimizers_summary.py "$out" --figure studies/optimizers/optimizers.png
