#!/usr/bin/env bash
# The body-plan study of studies/swimmers/README.md: the eel and the fish on the paper's task (default GA,
# default light), seeds 0-4 each, then `aquaevo analyze` of every elite and the table. The flatfish
# rows come from the reproduction study (studies/reproduction/study.sh; its pressure-seed0..4 runs are linked
# in as flatfish-seed0..4 when they exist). Unfinished runs resume when the script is run again.
# Usage: bash studies/swimmers/swimmers.sh [OUT_DIR]   (default runs/swimmers; KINDS, SEEDS override;
# CONFIG=examples/water.toml: in the physical water)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/swimmers}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
mkdir -p "$out"
for kind in ${KINDS:-eel fish}; do
  for seed in ${SEEDS:-0 1 2 3 4}; do
    run="$out/$kind-seed$seed"
    if [[ -f "$run/history.csv" && -f "$run/checkpoint.npz" ]]; then
      "$bin" evolve --resume "$run" --quiet
    else
      "$bin" evolve ${CONFIG:+--config "$CONFIG"} --creature "$kind" --seed "$seed" --out "$run" \
        --quiet
    fi
  done
done
for seed in ${SEEDS:-0 1 2 3 4}; do  # (the reproduction study is in the paper's water only)
  if [[ -z ${CONFIG:-} && -d runs/study/pressure-seed$seed && ! -e "$out/flatfish-seed$seed" ]]; then
    ln -s "$(realpath runs/study/pressure-seed$seed)" "$out/flatfish-seed$seed"
  fi
done
for run in "$out"/*-seed*/; do
  [[ -f "$run/analysis.json" && "$run/analysis.json" -nt "$run/elite.npz" &&
     "$run/analysis.json" -nt src/aquaevo/measure/swimming.py ]] ||
    "$bin" analyze "$run" --json > "$run/analysis.json"
done
"$py" studies/swimmers/swimmers_summary.py "$out"
