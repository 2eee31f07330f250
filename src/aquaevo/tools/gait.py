"""The creature checks of ``aquaevo validate``: a gait must be real, not a numerical artefact.

- the timestep convergence criterion (``aquaevo.measure.convergence``): each evolved elite's
  fitness at dt/2 and dt/4, one by one; for genomes drawn at random, the median change at dt/2
  over a handful (they tumble chaotically: a single one's change is sensitivity, not
  discretisation error);
- ``joint_speed_excess``: over an episode, no joint moves more than 20 % faster than the largest
  speed any servo was commanded. A servo chattering against its torque limit or beyond its
  integrator's stability overshoots by +25 % to factors of 40 (studies/timestep/). The bound is
  taken over the creature, not joint by joint: the water and the neighbouring joints
  legitimately swing a joint (with the default 8 ms servos, evolved elites reach +16 %, the same
  at dt, dt/2 and dt/4: physics, not an artefact).
"""

from __future__ import annotations

import mujoco
import numpy as np

from aquaevo.brain.reference import state_slices
from aquaevo.evaluate import Evaluator
from aquaevo.measure.convergence import HALF_DT_TOL, refined, relative_change, timestep_convergence
from aquaevo.optim.factory import initial_genome
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water.checks import Check

SPEED_TOL = 0.20


def joint_speed_excess(settings: EpisodeSettings, genome: np.ndarray) -> float:
    """(largest |joint speed| of any joint at any physics step) / (largest |command| of any servo
    at any control step) - 1, over one episode. An oscillator's command is its target speed; a
    position servo's (brain.position_servos, every servo of the steering CPG) is the speed it is
    commanded at each physics step (its target is an angle)."""
    world = build_world(settings)
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = genome
    n = settings.creature.n_actuators
    target = state_slices(n, world.layout.n_out)["target"]
    dofs = [model.jnt_dofadr[model.actuator_trnid[i, 0]] for i in range(n)]
    position = np.full(n, settings.brain.kind == "cpg")
    position[settings.position_indices] = True
    speed, command = np.zeros(n), np.zeros(n)
    for _ in range(settings.task.steps):
        mujoco.mj_forward(model, data)
        oscillator = np.abs(data.plugin_state[world.brain_state][target])
        command = np.maximum(command, np.where(position, 0.0, oscillator))
        for _ in range(settings.physics.substeps):
            mujoco.mj_step(model, data)
            speed = np.maximum(speed, np.abs(data.qvel[dofs]))
            command = np.maximum(command, np.where(position, np.abs(data.ctrl), 0.0))
    return float(speed.max() / max(command.max(), 1e-12) - 1.0)


def creature_checks(genomes: np.ndarray, settings: EpisodeSettings | None = None,
                    *, label: str = "random", per_genome: bool = False) -> list[Check]:
    """The creature checks for genomes (P, n): fitness at half the timestep (each genome's with
    ``per_genome``, else the median over them) and each genome's joint speeds."""
    settings = settings or EpisodeSettings()
    checks = []
    if per_genome:  # the convergence criterion, genome by genome
        for i, genome in enumerate(genomes):
            r = timestep_convergence(genome, settings)
            for key, name in (("half_dt", "half"), ("quarter_dt", "quarter")):
                change = r[f"change_{key}"]
                checks.append(Check(f"creature_{label}{i}_fitness_at_{name}_dt", r["fitness"],
                                    r[f"fitness_{key}"], float(change),
                                    bool(change <= HALF_DT_TOL), HALF_DT_TOL, "eq. (4)"))
    else:
        f = Evaluator(settings).evaluate(genomes, reuse=False).fitness
        f2 = Evaluator(refined(settings, 2)).evaluate(genomes, reuse=False).fitness
        change = np.array([relative_change(a, b) for a, b in zip(f, f2, strict=True)])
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
    rng = np.random.default_rng(seed)
    layout = settings.layout
    return np.stack([initial_genome(layout.size, layout.n_act, rng) for _ in range(count)])
