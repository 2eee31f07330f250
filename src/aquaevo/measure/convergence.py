"""The timestep convergence criterion every evolved result states: a real gait survives a finer
timestep.

``timestep_convergence``: a genome's fitness f re-simulated at half and at a quarter of the physics
timestep (2x and 4x the substeps, same control rate) changes by at most 3 % of f(dt):
|f(dt/2) - f(dt)| <= 0.03 f(dt) and |f(dt/4) - f(dt)| <= 0.03 f(dt). Evolved elites are checked
one by one (``aquaevo validate --run``, and ``aquaevo evolve`` at the end of every run). Genomes
drawn at random tumble chaotically: about 1 in 6 of them changes by more than 3 % at dt/2, and as
often again between dt/2 and dt/4 (see docs/explanation/timestep.md), which is sensitivity, not
discretisation error. For random genomes the check is therefore on the median over a handful
(``aquaevo.tools.gait``); evolved elites (regular gaits) are checked one by one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from aquaevo.evaluate import Evaluator
from aquaevo.task.world import EpisodeSettings

HALF_DT_TOL = 0.03  # the convergence criterion's tolerance, a fraction of f(dt)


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
            f"it may exploit the discretisation (docs/explanation/timestep.md)")
