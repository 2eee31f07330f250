"""The creature checks of ``aquaevo validate``: a gait must be real, not a numerical artefact.

- fitness at half the timestep: a genome's fitness changes by less than 3 % when re-simulated at
  half the physics timestep (twice the substeps, same control rate). Genomes drawn at random
  tumble chaotically: about 1 in 6 of them changes by more than 3 % at dt/2, and as often again
  between dt/2 and dt/4 (see docs/creature.md), which is sensitivity, not discretisation error. For
  random genomes the check is therefore on the median over a handful; evolved elites (regular
  gaits) are checked one by one.
- ``joint_speed_excess``: over an episode, no joint moves more than 10 % faster than the largest
  speed any servo was commanded. A servo chattering against its torque limit overshoots by factors
  of 2-40 (NOTES-mujoco.md; reproduced here with one gain for every joint). The bound is taken over
  the creature, not joint by joint: a joint commanded to little is legitimately swung by its
  neighbours (measured: a middle joint commanded 0 rad/s driven to 2.7 rad/s while the head
  joint's servo starts at its torque limit), which is physics, not an artefact.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from aquaevo.brain.reference import state_slices
from aquaevo.evaluate import Evaluator
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water.checks import Check

HALF_DT_TOL = 0.03
SPEED_TOL = 0.10


def half_timestep(settings: EpisodeSettings) -> EpisodeSettings:
    return replace(settings, physics=replace(settings.physics,
                                             substeps=2 * settings.physics.substeps))


def joint_speed_excess(settings: EpisodeSettings, genome: np.ndarray) -> float:
    """(largest |joint speed| of any joint at any physics step) / (largest |command| of any servo
    at any control step) - 1, over one episode."""
    world = build_world(settings)
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = genome
    n = settings.creature.n_actuators
    target = state_slices(n)["target"]
    dofs = [model.jnt_dofadr[model.actuator_trnid[i, 0]] for i in range(n)]
    speed, command = np.zeros(n), np.zeros(n)
    for _ in range(settings.task.steps):
        mujoco.mj_forward(model, data)
        command = np.maximum(command, np.abs(data.plugin_state[world.brain_state][target]))
        for _ in range(settings.physics.substeps):
            mujoco.mj_step(model, data)
            speed = np.maximum(speed, np.abs(data.qvel[dofs]))
    return float(speed.max() / max(command.max(), 1e-12) - 1.0)


def creature_checks(genomes: np.ndarray, settings: EpisodeSettings | None = None,
                    *, label: str = "random", per_genome: bool = False) -> list[Check]:
    """The creature checks for genomes (P, n): fitness at half the timestep (each genome's with
    ``per_genome``, else the median over them) and each genome's joint speeds."""
    settings = settings or EpisodeSettings()
    f = Evaluator(settings).evaluate(genomes, reuse=False).fitness
    f2 = Evaluator(half_timestep(settings)).evaluate(genomes, reuse=False).fitness
    with np.errstate(invalid="ignore"):
        change = np.where(np.isfinite(f + f2), np.abs(f - f2) / np.abs(f2), np.inf)
    checks = []
    if per_genome:
        for i in range(len(genomes)):
            checks.append(Check(f"creature_{label}{i}_fitness_at_half_dt", float(f2[i]),
                                float(f[i]), float(change[i]), bool(change[i] < HALF_DT_TOL),
                                HALF_DT_TOL, "eq. (4)"))
    else:
        median = float(np.median(change))
        checks.append(Check(f"creature_{label}_median_fitness_change_at_half_dt", 0.0, median,
                            median, bool(median < HALF_DT_TOL), HALF_DT_TOL, "fraction"))
    for i, genome in enumerate(genomes):
        excess = joint_speed_excess(settings, genome)
        checks.append(Check(f"creature_{label}{i}_joint_speed_over_command", 0.0, excess,
                            max(excess, 0.0), bool(excess <= SPEED_TOL), SPEED_TOL,
                            "fraction"))
    return checks


def random_genomes(settings: EpisodeSettings, count: int = 6, seed: int = 0) -> np.ndarray:
    """Genomes from the GA's initial distribution, for the checks."""
    from aquaevo.bench import initial_genome

    rng = np.random.default_rng(seed)
    layout = settings.layout
    return np.stack([initial_genome(layout.size, layout.n_act, rng) for _ in range(count)])
