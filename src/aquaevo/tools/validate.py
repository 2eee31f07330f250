"""``aquaevo validate``: closed-form physics checks of the whole simulation stack."""

from __future__ import annotations

from dataclasses import replace

from aquaevo.water.checks import Check, all_checks
from aquaevo.water.config import WaterConfig


def run_checks(water: WaterConfig | None = None, *, creature: bool = True,
               runs: tuple = ()) -> list[Check]:
    """Run every check (the water's closed forms, then the creature's, then each given run
    directory's elite, one by one, at that run's own settings) and return the results."""
    checks = [thunk() for thunk in all_checks(water)]
    if creature:
        from aquaevo.creature import KINDS
        from aquaevo.task.world import EpisodeSettings
        from aquaevo.tools.gait import creature_checks, random_genomes

        settings = EpisodeSettings() if water is None else EpisodeSettings(water=water)
        checks += creature_checks(random_genomes(settings), settings)
        # the other built-in body plans, in this water
        for other in (KINDS[k]() for k in ("eel", "fish", "shark", "ray")):
            s = replace(settings, creature=other)
            checks += creature_checks(random_genomes(s), s, label=f"random_{other.kind}")
    for run_dir in runs:
        from pathlib import Path

        from aquaevo.experiment.rundir import load_elite, saved_settings
        from aquaevo.tools.gait import creature_checks

        settings = saved_settings(Path(run_dir)).episode
        genome, _ = load_elite(Path(run_dir), settings.genome_size)
        settings, genome = settings.body_of(genome)
        checks += creature_checks(genome[None], settings, label=f"elite_{Path(run_dir).name}_",
                                  per_genome=True)
    return checks


def summary(checks: list[Check]) -> dict:
    """The ``--json`` document: ``{"passed": bool, "checks": [...]}``."""
    return {"passed": all(c.passed for c in checks), "checks": [c.as_dict() for c in checks]}


def format_table(checks: list[Check]) -> str:
    width = max(len(c.name) for c in checks)
    lines = [f"{'check':<{width}}  {'expected':>13}  {'measured':>13}  {'rel_error':>9}  "
             f"{'tolerance':>9}  result"]
    for c in checks:
        lines.append(
            f"{c.name:<{width}}  {c.expected:>13.6g}  {c.measured:>13.6g}  {c.rel_error:>9.2e}  "
            f"{c.tolerance:>9.1e}  {'pass' if c.passed else 'FAIL'}  [{c.unit}]"
        )
    failed = sum(not c.passed for c in checks)
    lines.append(f"{len(checks) - failed} passed, {failed} failed")
    lines.append(LEGEND)
    return "\n".join(lines)


LEGEND = """columns: expected: the closed-form value (the creature checks: fitness at dt, or 0 for a
  change); measured: what the simulation gives; rel_error: |measured - expected| / |expected|
  (the absolute error where expected is 0); a check passes when rel_error <= tolerance; [unit]
  of expected and measured. Creature checks: *_fitness_at_half_dt / _quarter_dt: the fitness at
  dt/2 and dt/4 against that at dt (the convergence criterion); *_median_fitness_change_at_
  half_dt: the median relative change of six random genomes; *_joint_speed_over_command: the
  fastest joint's speed over the largest servo command, minus 1 (0 or less: no joint outruns
  its servo's command; its error is the excess, allowed up to the tolerance)"""
