"""The measurements of docs/scale.md, on this machine, in one run (ratios taken together):
1. generation time at the paper's settings (flatfish, population 20: 15 new genomes a generation)
   for the local backend (1 and all threads) and the Ray backend (1 and 2 actors of 1 thread, 1
   actor of 2 threads), each the median over generations 2.. of a 25-generation run (the first
   generation, which simulates all 20 and builds the batch, and Ray's start are left out);
2. a sweep of 4 runs (40 generations each) one after another locally (all threads) against side by
   side on Ray (1 thread each);
3. the model t(n) = c0 + c1 ceil(15 / n) of generation time against n actors of 1 thread, fitted
   to the Ray measurements, and what it predicts.
Usage: python benchmarks/scale.py [--json PATH]"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
AQUAEVO = [sys.executable, "-m", "aquaevo.cli"]
ENV = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
ENV.pop("RAY_ADDRESS", None)


def generation_time(tmp: Path, name: str, flags: list[str], generations: int = 25) -> dict:
    run = tmp / name
    t = time.perf_counter()
    subprocess.run([*AQUAEVO, "evolve", "--seed", "0", "--generations", str(generations),
                    "--out", str(run), "--quiet", *flags], check=True, env=ENV,
                   capture_output=True)
    wall = time.perf_counter() - t
    elapsed = np.loadtxt(run / "history.csv", delimiter=",", skiprows=1)[:, 5]
    per = np.diff(elapsed)[1:]  # generations 2..: 15 new genomes each
    history = (run / "history.csv").read_text().splitlines()
    return {"flags": flags, "median_s": float(np.median(per)), "wall_s": wall,
            "history": [",".join(r.split(",")[:5]) for r in history]}


def sweep_time(tmp: Path, name: str, flags: list[str]) -> float:
    cfg = tmp / "sweep.toml"
    cfg.write_text("[run]\ngenerations = 40\n")
    t = time.perf_counter()
    subprocess.run([*AQUAEVO, "sweep", "--config", str(cfg), "--seeds", "0-3", "--out",
                    str(tmp / name), "--quiet", *flags], check=True, env=ENV,
                   capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    tmp = Path(tempfile.mkdtemp(prefix="aquaevo-scale-"))
    try:
        cases = {
            "local, 1 thread": ["--threads", "1"],
            f"local, {cores} threads": ["--threads", str(cores)],
            "ray, 1 actor x 1 thread": ["--backend", "ray", "--ray-actors", "1", "--threads", "1"],
            "ray, 2 actors x 1 thread": ["--backend", "ray", "--ray-actors", "2",
                                         "--threads", "1"],
            "ray, 1 actor x 2 threads": ["--backend", "ray", "--ray-actors", "1",
                                         "--threads", "2"],
        }
        gen = {k: generation_time(tmp, f"g{i}", f) for i, (k, f) in enumerate(cases.items())}
        same = len({tuple(g["history"]) for g in gen.values()}) == 1
        for g in gen.values():
            del g["history"]
        local_all = gen[f"local, {cores} threads"]["median_s"]
        overhead = {k: g["median_s"] / local_all - 1 for k, g in gen.items()}
        # the model t(n) = c0 + c1 ceil(15 / n), from 1 and 2 actors of 1 thread
        t1, t2 = gen["ray, 1 actor x 1 thread"]["median_s"], gen["ray, 2 actors x 1 thread"][
            "median_s"]
        c1 = (t1 - t2) / (15 - 8)
        c0 = t1 - 15 * c1
        model = {str(n): c0 + c1 * math.ceil(15 / n) for n in (1, 2, 4, 8, 15, 16, 32)}
        seq = sweep_time(tmp, "seq", ["--threads", str(cores)])
        par = sweep_time(tmp, "par", ["--backend", "ray", "--threads", "1"])
        result = {"cores": cores, "generation": gen, "overhead_vs_local_all_threads": overhead,
                  "histories_identical": same,
                  "model": {"c0_s": c0, "c1_s": c1, "predicted_s": model},
                  "sweep_4_runs_40_generations": {"local_sequential_s": seq, "ray_side_by_side_s":
                                                  par, "ratio": seq / par}}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
