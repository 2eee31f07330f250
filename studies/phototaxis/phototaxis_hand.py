"""What the shark's body can reach with a steering CPG set by hand (no evolution): the held-out
test of studies/phototaxis/README.md (32 lights, the held-out seed of run seed 0) for a few
hand-set
genomes of ``[brain] kind = "cpg"`` (docs/explanation/brains.md, "The steering CPG"): the same
wave down
the body's three joints (amplitude A, phases 0, -1, -2 rad, 2 Hz), each body joint bending by Ky
towards the light's bearing, both fins pitching by Kp towards its elevation, the fins' beat 0.
Also the normalised fitness of training (the mean over the 32 lights of eq. (4) over the
motionless), to set beside a run's history.
Usage: python studies/phototaxis/phototaxis_hand.py [--json]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from aquaevo.brain.config import BrainConfig
from aquaevo.evaluate import Evaluator
from aquaevo.experiment.settings import load_settings
from aquaevo.measure.phototaxis import held_out_seed, phototaxis
from aquaevo.task.lights import LightDistribution, motionless_genome

RECIPE = Path(__file__).resolve().parents[2] / "examples" / "phototaxis.toml"
# (name, body amplitude A per joint, body bearing gain Ky, fins' elevation gain Kp)
CASES = (
    ("gentle wave, gentle turn", (0.6, 1.0, 1.4), 1.5, 2.0),
    ("gentle wave, fins level", (0.6, 1.0, 1.4), 1.5, 0.0),
    ("large wave, hard turn", (2.0, 2.0, 2.0), 3.0, 2.0),
    ("large wave, hard turn, fins level", (2.0, 2.0, 2.0), 3.0, 0.0),
)


def genome(amplitude, ky: float, kp: float) -> np.ndarray:
    """The shark's CPG genome [A, B, Ky, Kp, Ka (5 each), g, phi (5)]: servos m1-m3, the fins."""
    return np.concatenate([[*amplitude, 0, 0], np.zeros(5), [ky, ky, ky, 0, 0],
                           [0, 0, 0, kp, kp], np.zeros(5), [3.0], [0.0, -1.0, -2.0, 0.0, 0.0]])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    episode = replace(load_settings(RECIPE).episode, brain=BrainConfig(kind="cpg"))
    lights = LightDistribution.of_task(episode.task).sample(
        np.random.default_rng(held_out_seed(0)), 32, episode.task.start)
    evaluator = Evaluator(episode, threads=1)
    still = evaluator.evaluate_lights(motionless_genome(evaluator.world.layout)[None], lights)[0]
    out = []
    for name, amplitude, ky, kp in CASES:
        g = genome(amplitude, ky, kp)
        doc = phototaxis(g, episode, run_seed=0)
        f = evaluator.evaluate_lights(g[None], lights)[0]
        out.append({"case": name, "A": list(amplitude), "Ky": ky, "Kp": kp,
                    "reached": sum(r["reached"] for r in doc["lights"]),
                    "success_rate": doc["success_rate"],
                    "median_closest_m": doc["median_closest_m"],
                    "fitness": float(np.mean(f[0] / still[0]))})
    if args.json:
        print(json.dumps(out, indent=1))
        return
    print("| hand-set CPG | A | Ky | Kp | held-out reached | median closest (m) | fitness |")
    print("|---|---|---|---|---|---|---|")
    for r in out:
        print(f"| {r['case']} | {', '.join(f'{a:g}' for a in r['A'])} | {r['Ky']:g} | "
              f"{r['Kp']:g} | {r['reached']} / 32 | {r['median_closest_m']:.2f} | "
              f"{r['fitness']:.3f} |")


if __name__ == "__main__":
    main()
