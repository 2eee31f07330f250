"""The creature checks of ``aquaevo validate``: a gait must be real, not a numerical artefact.

- timestep convergence (``timestep_convergence``, the criterion every evolved result states): a
  genome's fitness f re-simulated at half and at a quarter of the physics timestep (2x and 4x the
  substeps, same control rate) changes by at most 3 % of f(dt): |f(dt/2) - f(dt)| <= 0.03 f(dt)
  and |f(dt/4) - f(dt)| <= 0.03 f(dt). Evolved elites are checked one by one (``aquaevo validate
  --run``, and ``aquaevo evolve`` at the end of every run). Genomes drawn at random
  tumble chaotically: about 1 in 6 of them changes by more than 3 % at dt/2, and as often again
  between dt/2 and dt/4 (see docs/creature.md), which is sensitivity, not discretisation error. For
  random genomes the check is therefore on the median over a handful; evolved elites (regular
  gaits) are checked one by one.
- ``joint_speed_excess``: over an episode, no joint moves more than 20 % faster than the largest
  speed any servo was commanded. A servo chattering against its torque limit or beyond its
  integrator's stability overshoots by +25 % to factors of 40 (docs/creature.md's timestep table;
  NOTES-mujoco.md). The bound is taken over the creature, not joint by joint: the water and the
  neighbouring joints legitimately swing a joint (with the default 8 ms servos, evolved elites
  reach +16 %, the same at dt, dt/2 and dt/4: physics, not an artefact; round 1's 2 ms servos
  allowed a bound of 10 %).
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from aquaevo.brain.reference import state_slices
from aquaevo.evaluate import Evaluator
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water.checks import Check

HALF_DT_TOL = 0.03  # the convergence criterion's tolerance, a fraction of f(dt)
SPEED_TOL = 0.20


def refined(settings: EpisodeSettings, factor: int) -> EpisodeSettings:
    """The same episode at 1/factor of the physics timestep: factor x the substeps in effect (a
    creature's own, which ``settings.physics`` already holds), on ``physics`` (the creature's
    own key unset, so that it does not override them)."""
    creature = settings.creature
    if getattr(creature, "substeps", None) is not None:
        creature = replace(creature, substeps=None)
    return replace(settings, creature=creature,
                   physics=replace(settings.physics, substeps=factor * settings.physics.substeps))


def relative_change(f: float, f_fine: float) -> float:
    """|f_fine - f| / f; inf when either diverged."""
    return abs(f_fine - f) / abs(f) if np.isfinite(f) and np.isfinite(f_fine) else np.inf


def timestep_convergence(genome: np.ndarray, settings: EpisodeSettings, *,
                         threads: int | None = None) -> dict:
    """The convergence criterion for one genome: its fitness at dt (bit-identical to the
    evaluation's), dt/2 and dt/4, the relative changes (fractions of f(dt)) and ``passed``."""
    genome = np.asarray(genome, dtype=np.float64)[None]
    f = [float(Evaluator(refined(settings, k), threads=threads).evaluate(genome, reuse=False)
               .fitness[0]) for k in (1, 2, 4)]
    half, quarter = relative_change(f[0], f[1]), relative_change(f[0], f[2])
    return {"fitness": f[0], "fitness_half_dt": f[1], "fitness_quarter_dt": f[2],
            "change_half_dt": half, "change_quarter_dt": quarter,
            "tolerance": HALF_DT_TOL, "passed": bool(half <= HALF_DT_TOL and
                                                     quarter <= HALF_DT_TOL)}


def convergence_warning(result: dict) -> str | None:
    """The one ``warning:`` line for a genome that fails the criterion, else None."""
    if result["passed"]:
        return None

    def pct(x):
        return "diverged" if not np.isfinite(x) else f"{100 * x:.1f} %"

    return (f"warning: the elite is not converged in the timestep: its fitness changes by "
            f"{pct(result['change_half_dt'])} at dt/2 and {pct(result['change_quarter_dt'])} at "
            f"dt/4 (f(dt) = {result['fitness']:.2f}; allowed: {100 * result['tolerance']:.0f} %); "
            f"it may exploit the discretisation (docs/creature.md)")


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
    from aquaevo.bench import initial_genome

    rng = np.random.default_rng(seed)
    layout = settings.layout
    return np.stack([initial_genome(layout.size, layout.n_act, rng) for _ in range(count)])
