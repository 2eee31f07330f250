"""The study behind the default timestep, integrator and servo time constant of the flatfish.

For a handful of genomes from the GA's initial distribution, and each (integrator, substeps,
servo time constant), prints: the fitness change when re-simulated at half the timestep (median and
largest, relative), the joint speed's largest excess over the largest commanded speed (chatter
shows here), divergences, and closed-loop physics steps/s (one thread, batch of the genomes).
Usage: python studies/timestep/timestep_study.py [--genomes N] [--seed S]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from aquaevo.creature import FlatfishDesign
from aquaevo.evaluate import Evaluator
from aquaevo.optim.factory import initial_genome
from aquaevo.physics import PhysicsSettings
from aquaevo.task import EpisodeSettings
from aquaevo.tools.gait import joint_speed_excess


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--genomes", type=int, default=12)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--integrators", default="rk4,implicitfast")
    parser.add_argument("--substeps", default="1,2,3,4,8")
    parser.add_argument("--taus", default="0.002,0.005,0.008", help="servo time constants, s")
    args = parser.parse_args()
    base = EpisodeSettings()
    rng = np.random.default_rng(args.seed)
    genomes = np.stack([initial_genome(base.layout.size, base.layout.n_act, rng)
                        for _ in range(args.genomes)])
    print("integrator    substeps  dt       tau    | fitness change at dt/2: median   max | "
          "speed excess | diverged | steps/s (1 thread)")
    for integrator in args.integrators.split(","):
        for substeps in map(int, args.substeps.split(",")):
            for tau in map(float, args.taus.split(",")):
                s = replace(base, physics=PhysicsSettings(substeps=substeps, integrator=integrator),
                            creature=FlatfishDesign(motor_time_constant=tau))
                half = replace(s, physics=replace(s.physics, substeps=2 * substeps))
                ev = Evaluator(s, threads=1)
                start = time.perf_counter()
                f = ev.evaluate(genomes, reuse=False)
                rate = len(genomes) * ev.nstep / (time.perf_counter() - start)
                f2 = Evaluator(half, threads=1).evaluate(genomes, reuse=False).fitness
                rel = np.abs(f.fitness - f2) / f2
                excess = max(joint_speed_excess(s, g) for g in genomes[:4])
                print(f"{integrator:13s} {substeps:8d}  1/{round(1 / s.physics.timestep):<5d} "
                      f"{tau * 1000:4.1f}ms | {np.nanmedian(rel):>31.4f} {np.nanmax(rel):6.4f} | "
                      f"{excess:12.2f} | {int(f.diverged.sum()):8d} | {rate:,.0f}", flush=True)


if __name__ == "__main__":
    main()
