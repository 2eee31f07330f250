"""A travelling wave made by hand, as a genome of the creature's own network, to tell what a body
plan can do from what the paper's GA finds. One hidden unit is driven by the first eye's
cos(alpha) input (about 1 with the light ahead) and saturates every output at +1: every servo
gets R = r_max and Omega = omega_max (2 Hz), and the genome's phases phi_i = -i x lag make a
wave
running from head to tail. It is a point of the GA's own search space (no biases, the default
brain). Prints, per creature, water and lag, the fitness over the motionless one; then `aquaevo
analyze`'s measures of each creature's best lag. The waters (--waters): the paper's, the
physical
water of examples/water.toml, each of its terms alone on the paper's (occlusion, friction,
added_mass, shedding; and added_mass+shedding, the reactive pair), and MuJoCo's own ellipsoid
fluid model (its added mass and viscous-free quadratic drag on each geom's equivalent
ellipsoid, with gravcomp standing in for buoyancy, as in `aquaevo bench`; for it only the
fitness and the speed towards the light: the analysis rebuilds the world from the settings).
With --json PATH every row is also written there.
Usage: python studies/physical-water/hand_wave.py [--creatures eel,fish] [--waters
       paper,physical,mujoco]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np

from aquaevo.creature import creature_named
from aquaevo.evaluate import Evaluator, record
from aquaevo.measure.analysis import analyze, motionless_fitness
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.tools.bench import builtin_fluid_spec
from aquaevo.water.config import PHYSICAL


def wave_genome(settings: EpisodeSettings, lag: float) -> np.ndarray:
    layout = settings.layout
    n = layout.n_act
    w1 = np.zeros((layout.n_in, layout.n_hidden))
    w2 = np.zeros((layout.n_hidden, layout.n_out))
    w1[7 * n + 1, 0] = 3.0  # the first eye's cos(alpha) (after 6 joint and 1 phase inputs each)
    w2[0, :] = 5.0  # tanh(5 x 0.995) = 0.9999: R = r_max, Omega = omega_max
    return np.concatenate([w1.ravel(), w2.ravel(), -lag * np.arange(n)])


# the waters besides the paper's and MuJoCo's: the physical one, and each of its terms alone
TERMS = {"physical": PHYSICAL, "occlusion": {"occlusion": True},
         "friction": {"skin_friction": PHYSICAL["skin_friction"]},
         "added_mass": {"added_mass": True}, "shedding": {"shedding": True},
         "added_mass+shedding": {"added_mass": True, "shedding": True}}


def ellipsoid_world(settings: EpisodeSettings):
    """The world with MuJoCo's ellipsoid fluid model instead of the water plugin."""
    return replace(build_world(settings),
                   model=builtin_fluid_spec(settings, brain=True).compile())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--creatures", default="flatfish,eel,fish")
    parser.add_argument("--waters", default="paper,physical,mujoco")
    parser.add_argument("--lags", default="0.4,0.6,0.8,1.0,1.2,1.4,1.6")
    parser.add_argument("--json", default=None, help="write every row to this file")
    args = parser.parse_args()
    lags = [float(v) for v in args.lags.split(",")]
    rows = []
    for name in args.creatures.split(","):
        for water in args.waters.split(","):
            settings = EpisodeSettings(creature=creature_named(name))
            if water in TERMS:
                settings = replace(settings, water=replace(settings.water, **TERMS[water]))
            world = ellipsoid_world(settings) if water == "mujoco" else None
            still = motionless_fitness(settings)
            genomes = np.stack([wave_genome(settings, lag) for lag in lags])
            fitness = Evaluator(settings, world=world).evaluate(genomes, reuse=False).fitness
            for lag, f in zip(lags, fitness, strict=True):
                print(f"{name:8s} {water:8s} lag {lag:.2f} rad: fitness {f:8.1f}, "
                      f"ratio {f / still:.3f}")
            best = lags[int(np.argmin(fitness))]
            genome = wave_genome(settings, best)
            if world is None:
                a = analyze(genome, settings)
                keys = ("fitness", "fitness_half_dt", "fitness_quarter_dt",
                        "timestep_converged", "min_distance_m", "body_lengths_per_s",
                        "beat_frequency_hz", "tail_amplitude_m", "strouhal", "slip_ratio",
                        "cost_of_transport")
                row = {k: a[k] for k in keys}
            else:
                rec = record(genome, world=world)
                dist = rec.light_distance(settings.task.light)
                duration = settings.task.steps * settings.physics.control_dt
                row = {"fitness": rec.fitness, "min_distance_m": float(dist.min()),
                       "speed_to_light_mps": float((dist[0] - dist[-1]) / duration)}
            row = {"creature": name, "water": water, "lag": best,
                   "motionless_fitness": still, **row}
            rows.append(row)
            print(json.dumps(row))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
