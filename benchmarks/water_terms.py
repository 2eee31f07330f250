"""What each term of the physical water costs, term by term, on a built-in creature.

One run, one thread: the creature's commands of one closed-loop episode (a genome from the GA's
initial distribution) are recorded once, then replayed natively (`mujoco.rollout`) in a model
without water, in the paper's water, with each physical term alone and with all four
(examples/water.toml's values), interleaved over the repeats so that machine noise hits them
alike; the best of the repeats is kept. Prints steps/s, microseconds per step and the ratio to the
paper's water (the figure `aquaevo bench`'s `physical_water_steps_per_s` gives for the flatfish).
Usage: python benchmarks/water_terms.py [--creature NAME] [--repeats N] [--json]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np

from aquaevo.creature import creature_named
from aquaevo.task.world import EpisodeSettings, build_spec
from aquaevo.tools.bench import _rate, initial_genome, record_commands
from aquaevo.water.config import PHYSICAL

WATERS = {
    "bare": None,
    "paper": {},
    "occlusion": {"occlusion": True},
    "skin_friction": {"skin_friction": PHYSICAL["skin_friction"]},
    "occlusion+skin_friction": {"occlusion": True, "skin_friction": PHYSICAL["skin_friction"]},
    "added_mass": {"added_mass": True},
    "shedding": {"shedding": True},
    "physical": PHYSICAL,
}


def term_rates(kind: str, repeats: int = 5, seed: int = 0) -> dict[str, float]:
    settings = EpisodeSettings(creature=creature_named(kind))
    genome = initial_genome(settings.layout.size, settings.layout.n_act,
                            np.random.default_rng(seed))
    control = record_commands(settings, genome)
    models = {}
    for name, water in WATERS.items():
        if water is None:
            models[name] = build_spec(settings, brain=False, water=False).compile()
        else:
            s = replace(settings, water=replace(settings.water, **water))
            models[name] = build_spec(s, brain=False).compile()
    rates = dict.fromkeys(models, 0.0)
    for _ in range(repeats):
        for name, model in models.items():
            rates[name] = max(rates[name], _rate(model, len(control), control, 1))
    return rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--creature", default="flatfish")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rates = term_rates(args.creature, args.repeats)
    if args.json:
        print(json.dumps({"creature": args.creature, "steps_per_s": rates}, indent=2))
        return
    print(f"{args.creature}, one thread, commands replayed (best of {args.repeats})")
    for name, r in rates.items():
        print(f"  {name:24s} {r:9.0f} steps/s {1e6 / r:7.1f} us/step "
              f"{r / rates['paper']:5.2f} of the paper's water")


if __name__ == "__main__":
    main()
