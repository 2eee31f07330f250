"""The timestep convergence of evolved elites, and what their joints do at the limits.

For each run directory: the elite's fitness at the run's timestep dt and at finer ones (dt/2, dt/4
by default: the criterion of ``aquaevo.measure.convergence``), and at each, the largest joint angle
over its limit (1.00 = exactly at the limit; more: the soft limit constraint gave way) and the
share of control steps each joint spends within 2 % of a limit. ``--set brain.limit_brake=0``
re-simulates the same genome with a setting changed (a different controller, for comparison).
Usage: python studies/timestep/convergence_study.py RUN_DIR... [--factors 1,2,4] [--set KEY=VALUE]
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from aquaevo.evaluate import Evaluator, record
from aquaevo.experiment.rundir import load_elite, saved_settings
from aquaevo.measure.analysis import joint_limits
from aquaevo.measure.convergence import refined
from aquaevo.task.world import build_world


def limit_use(genome: np.ndarray, settings) -> tuple[float, list[float]]:
    """(largest |angle| / limit over all joints, share of steps within 2 % of a limit per joint)"""
    world = build_world(settings)
    rec = record(genome, world=world)
    angle = np.abs(rec.joint_angle) / joint_limits(world.model)
    return float(angle.max()), [float(np.mean(a > 0.98)) for a in angle.T]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--factors", default="1,2,4",
                        help="timestep divisors (1 = the run's own dt)")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="change an episode setting (a number) before re-simulating")
    args = parser.parse_args()
    factors = [int(f) for f in args.factors.split(",")]
    print("run | " + " | ".join(f"f(dt/{k})" for k in factors) + " | change at finest | "
          "max angle / limit | time within 2 % of a limit, per joint")
    for run in args.runs:
        settings = saved_settings(run).episode
        for item in args.set:
            key, value = item.split("=")
            section, name = key.split(".")
            settings = replace(settings, **{section: replace(getattr(settings, section),
                                                             **{name: float(value)})})
        genome, _ = load_elite(run, settings.layout.size)
        f = [float(Evaluator(refined(settings, k), threads=1).evaluate(genome[None], reuse=False)
                   .fitness[0]) for k in factors]
        over, near = limit_use(genome, settings)
        print(f"{run.name} | " + " | ".join(f"{x:.1f}" for x in f)
              + f" | {100 * (f[-1] - f[0]) / f[0]:+.2f} % | {over:.3f} | "
              + ", ".join(f"{x:.2f}" for x in near), flush=True)


if __name__ == "__main__":
    main()
