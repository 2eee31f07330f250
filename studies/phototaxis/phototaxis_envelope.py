"""Where a phototaxis elite stops reaching: its held-out test on more lights than the 32 of
``aquaevo phototaxis`` (a tighter estimate of the success rate) and on lights beyond the task's
distribution (farther, steeper), each from a stream of its own that no training and no other
test uses. A light is reached when the eyes' mean comes within 0.5 m of it (as everywhere).
Usage: python studies/phototaxis/phototaxis_envelope.py RUN... [--json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from aquaevo.experiment.rundir import load_elite, saved_settings
from aquaevo.measure.phototaxis import light_distances
from aquaevo.task.lights import LightDistribution

# (name, distances (m), elevation (deg, either way), lights, the stream's offset from the run seed)
TESTS = (
    ("the task's distribution, 128 lights", (2.0, 4.0), 30.0, 128, 2**33),
    ("farther: 4-6 m", (4.0, 6.0), 30.0, 32, 2**33 + 2**20),
    ("steeper: within +-60 deg", (2.0, 4.0), 60.0, 32, 2**33 + 2**21),
)


def envelope(run: Path) -> dict:
    settings = saved_settings(run)
    episode = settings.episode
    genome, _ = load_elite(run, episode.layout.size)
    out = {"run": str(run), "seed": settings.run.seed, "tests": []}
    for name, distance, elevation, n, offset in TESTS:
        rng = np.random.default_rng(offset + settings.run.seed)
        lights = LightDistribution(distance, elevation).sample(rng, n, episode.task.start)
        res = light_distances(genome, episode, lights)
        closest = [r["closest_m"] for r in res]
        out["tests"].append({"test": name, "distance_m": list(distance),
                             "elevation_deg": elevation, "n_lights": n,
                             "reached": sum(r["reached"] for r in res),
                             "median_closest_m": float(np.median(closest)),
                             "lights": res})
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = [envelope(r) for r in args.runs]
    if args.json:
        print(json.dumps(results, indent=1))
        return
    print("| run | seed | " + " | ".join(t[0] for t in TESTS) + " |")
    print("|---|---|" + "---|" * len(TESTS))
    for r in results:
        cells = [f"{t['reached']} / {t['n_lights']} ({100 * t['reached'] / t['n_lights']:.0f} %, "
                 f"median {t['median_closest_m']:.2f} m)" for t in r["tests"]]
        print(f"| {Path(r['run']).name} | {r['seed']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
