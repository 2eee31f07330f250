"""A run's elite simulated anew on the run's own task, to compare with the fitness recorded for it.

A single-light run's elite is one episode of ``task.light``. A multi-light run's elite was scored
on the K lights of the generation that found it (``elite.npz``'s ``generation``), each divided by
a motionless body's fitness for that light: those lights are drawn again from the run's light
stream (``aquaevo.task.lights.TrainingLights``, seeded by ``run.seed``), and the motionless
normalisers simulated again beside the elite. Evaluation is deterministic, so the fitness equals
the recorded one to the bit.
"""

from __future__ import annotations

import numpy as np

from aquaevo.evaluate.backend import make_evaluator
from aquaevo.experiment.settings import Settings
from aquaevo.task.lights import TrainingLights


def generation_lights(settings: Settings, generation: int) -> np.ndarray:
    """(K, 3) m: the training lights of ``generation`` (0-based) of a multi-light run."""
    if not settings.task.multi_light:
        raise ValueError("a single-light run has no training lights but task.light")
    if generation < 0 or generation >= settings.run.generations:
        raise ValueError(f"generation must be in 0..{settings.run.generations - 1}, got "
                         f"{generation}")
    lights = TrainingLights(settings.task, settings.run.seed)
    for _ in range(generation + 1):
        current = lights.for_generation()
    return np.array(current)


def elite_fitness(settings: Settings, genome: np.ndarray, generation: int | None, *,
                  threads: int | None = None) -> float:
    """The fitness of ``genome`` (a whole genome of the run: its body genes too, where the body
    evolves) on the run's task, as the run scored it in ``generation`` (multi-light runs; a
    single-light run ignores it); +inf when it diverges."""
    evaluator, release = make_evaluator(settings.episode, threads, None)
    try:
        genomes = np.asarray(genome, dtype=np.float64)[None]
        if settings.task.multi_light:
            if generation is None:
                raise ValueError("a multi-light run's fitness needs the generation that scored "
                                 "it (elite.npz's generation)")
            result = evaluator.evaluate_multi(genomes, generation_lights(settings, generation),
                                              reuse=False)
        else:
            result = evaluator.evaluate(genomes, reuse=False)
    finally:
        release()
    return float(result.fitness[0])
