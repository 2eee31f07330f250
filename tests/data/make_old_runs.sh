#!/usr/bin/env bash
# Writes tests/data/old-runs/: small run directories of the GA, CMA-ES and nevergrad written by
# aquaevo as it was before the packages were regrouped (commit in old-runs/COMMIT), with what that
# code gave when each was extended to 4 generations and resumed (expected-history.csv) and its
# `aquaevo analyze --json` (expected-analysis.json). Only the CLI is used, so the script runs
# against any version. tests/test_old_runs.py checks that today's code gives the same.
set -euo pipefail
cd "$(dirname "$0")"
AQ=${AQUAEVO:-../../.venv/bin/aquaevo}
rm -rf old-runs && mkdir old-runs
git rev-parse HEAD > old-runs/COMMIT
for kind in ga cmaes nevergrad; do
  cfg=old-runs/$kind.toml
  printf '[brain]\nhidden = 2\n[task]\nsteps = 120\n[optimizer]\nkind = "%s"\n[run]\ngenerations = 2\n' "$kind" > "$cfg"
  case $kind in
    ga) printf '[ga]\npopulation = 8\nelite = 2\nparents = 2\nrandom = 2\n' >> "$cfg";;
    cmaes) printf '[cmaes]\npopulation = 6\n' >> "$cfg";;
    nevergrad) printf '[nevergrad]\npopulation = 6\n' >> "$cfg";;
  esac
  $AQ evolve --config "$cfg" --out old-runs/$kind --seed 3 --threads 2 --quiet
  rm "$cfg"
  # what the code of that time made of it: extended to 4 generations, resumed, analysed
  tmp=$(mktemp -d); cp -r old-runs/$kind "$tmp/run"
  python3 - "$tmp/run/config.toml" <<'PY'
import re, sys
p = sys.argv[1]; t = open(p).read()
open(p, "w").write(re.sub(r"(?m)^generations = 2$", "generations = 4", t))
PY
  $AQ evolve --resume "$tmp/run" --threads 2 --quiet
  cut -d, -f1-5,7 "$tmp/run/history.csv" > old-runs/$kind/expected-history.csv
  $AQ analyze old-runs/$kind --json > old-runs/$kind/expected-analysis.json
  rm -rf "$tmp"
done
du -sh old-runs
