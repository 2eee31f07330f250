"""A travelling wave made by hand, as a genome of the creature's own network, to tell what a body
plan can do from what the paper's GA finds. One hidden unit is driven by the first eye's
cos(alpha) input (about 1 with the light ahead) and saturates every output at +1: every servo
gets R = r_max and Omega = omega_max (2 Hz), and the genome's phases phi_i = -i x lag make a wave
running from head to tail. It is a point of the GA's own search space (no biases, the default
brain). Prints, per creature and lag, the fitness over the motionless one; then `aquaevo analyze`'s
measures of each creature's best lag. Usage: python benchmarks/hand_wave.py [--creatures eel,fish]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from aquaevo.creature import creature_named
from aquaevo.evaluate import Evaluator
from aquaevo.measure.analysis import analyze, motionless_fitness
from aquaevo.task.world import EpisodeSettings


def wave_genome(settings: EpisodeSettings, lag: float) -> np.ndarray:
    layout = settings.layout
    n = layout.n_act
    w1 = np.zeros((layout.n_in, layout.n_hidden))
    w2 = np.zeros((layout.n_hidden, layout.n_out))
    w1[7 * n + 1, 0] = 3.0  # the first eye's cos(alpha) (after 6 joint and 1 phase inputs each)
    w2[0, :] = 5.0  # tanh(5 x 0.995) = 0.9999: R = r_max, Omega = omega_max
    return np.concatenate([w1.ravel(), w2.ravel(), -lag * np.arange(n)])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--creatures", default="flatfish,eel,fish")
    parser.add_argument("--lags", default="0.4,0.6,0.8,1.0,1.2,1.4,1.6")
    args = parser.parse_args()
    lags = [float(v) for v in args.lags.split(",")]
    for name in args.creatures.split(","):
        settings = EpisodeSettings(creature=creature_named(name))
        still = motionless_fitness(settings)
        fitness = Evaluator(settings).evaluate(np.stack([wave_genome(settings, lag)
                                                         for lag in lags]), reuse=False).fitness
        for lag, f in zip(lags, fitness, strict=True):
            print(f"{name:8s} lag {lag:.2f} rad: fitness {f:8.1f}, ratio {f / still:.3f}")
        best = lags[int(np.argmin(fitness))]
        a = analyze(wave_genome(settings, best), settings)
        keys = ("fitness", "fitness_half_dt", "fitness_quarter_dt", "timestep_converged",
                "min_distance_m", "body_lengths_per_s", "beat_frequency_hz", "tail_amplitude_m",
                "strouhal", "slip_ratio", "cost_of_transport")
        print(json.dumps({"creature": name, "lag": best, **{k: a[k] for k in keys}}))


if __name__ == "__main__":
    main()
