#!/usr/bin/env bash
# The reproduction study of studies/reproduction/README.md: the paper's full experiment with each drag reading
# (pressure on seeds 0-9, projected on seeds 0-4), each elite analysed (`aquaevo sweep`), then the
# summary figures. Unfinished runs resume when the script is run again; finished ones are kept.
# Usage: bash studies/reproduction/study.sh [OUT_DIR]   (default runs/study)
# PRESSURE_SEEDS / PROJECTED_SEEDS override the seeds (a sweep SPEC, e.g. 0-9 or 0,3,7-9);
# BACKEND=ray runs them side by side on Ray (see docs/howto/ray-cluster.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/study}
bin=${AQUAEVO:-.venv/bin/aquaevo}
py=${PYTHON:-.venv/bin/python}
mkdir -p "$out"
printf '[water]\ndrag = "pressure"\n' > "$out/pressure.toml"
printf '[water]\ndrag = "projected"\n' > "$out/projected.toml"
"$bin" sweep --config "$out/pressure.toml" --seeds "${PRESSURE_SEEDS:-0-9}" --out "$out" \
  --backend "${BACKEND:-local}" --quiet
"$bin" sweep --config "$out/projected.toml" --seeds "${PROJECTED_SEEDS:-0-4}" --out "$out" \
  --backend "${BACKEND:-local}" --quiet
"$py" studies/reproduction/study_summary.py "$out"
