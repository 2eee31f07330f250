"""What every optimizer is: ask/tell over flat float64 vectors, never MuJoCo.

An optimizer of genomes of ``n`` genes has
- ``ask() -> (P, n)`` float64, the genomes to evaluate (P may change between generations, e.g.
  after an IPOP restart of CMA-ES);
- ``tell(fitness)``: their fitness (P,), lower is better; NaN and +-inf mean diverged (worst);
- ``best_genome``, ``best_fitness``, ``best_generation``: the best told so far (finite only);
- ``generation``: the generation the next ``ask()`` returns;
- ``state_dict() -> dict``: everything needed to continue exactly, JSON-able values and NumPy
  arrays at its top level (the run's checkpoint stores the arrays as arrays, the rest as JSON),
  and ``load_state_dict(state)``.

Optimizers are chosen by ``[optimizer] kind`` (``make_optimizer``); each kind has its settings
section (``[ga]``, ``[cmaes]`` for both CMA kinds, ``[nevergrad]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

Sampler = Callable[[np.random.Generator, int, int], np.ndarray]  # (rng, count, n) -> (count, n)

KINDS = ("ga", "cmaes", "sep-cmaes", "nevergrad", "map-elites")
SECTION = {"ga": "ga", "cmaes": "cmaes", "sep-cmaes": "cmaes", "nevergrad": "nevergrad",
           "map-elites": "map_elites"}


@dataclass(frozen=True)
class OptimizerSettings:
    kind: str = field(default="ga", metadata={
        "unit": "-", "valid": '"ga", "cmaes", "sep-cmaes", "nevergrad" or "map-elites"',
        "doc": "the optimizer: ga (the paper's), cmaes or sep-cmaes (pycma), nevergrad, or "
               "map-elites (pyribs: a map of body plans, for bodies that evolve); its settings "
               "are the section of its name (both CMA kinds: [cmaes])"})

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"optimizer.kind must be one of {', '.join(KINDS)}, got "
                             f"{self.kind!r}")

    @property
    def section(self) -> str:
        """The settings section of this kind."""
        return SECTION[self.kind]


DIVERGED = 1e30  # what a diverged genome is told: finite, beyond any fitness of this project


def finite_fitness(fitness: np.ndarray, worst_told: float = -math.inf) -> np.ndarray:
    """The fitness a library is told: NaN and +-inf (diverged) become one finite value worse
    than every finite value told so far (``worst_told``) and of this batch: ``DIVERGED``, or
    beyond the largest finite value if that is larger. (Libraries rank, some against points told
    generations before, and several need finite numbers.)"""
    fitness = np.asarray(fitness, dtype=np.float64)
    ok = np.isfinite(fitness)
    if ok.all():
        return fitness
    worst = max([worst_told, *fitness[ok].tolist()])
    return np.where(ok, fitness, max(DIVERGED, worst + abs(worst) + 1.0))


class BestTracker:
    """The best (genome, fitness, generation) told so far; a mixin of the optimizers."""

    best_genome: np.ndarray | None = None
    best_fitness: float = math.inf
    best_generation: int = -1
    generation: int = 0
    worst_told: float = -math.inf  # the largest finite fitness told so far

    def _told(self, fitness: np.ndarray) -> np.ndarray:
        """What the library is told for ``fitness`` (and the worst so far updated)."""
        told = finite_fitness(fitness, self.worst_told)
        finite = fitness[np.isfinite(fitness)]
        if len(finite):
            self.worst_told = max(self.worst_told, float(finite.max()))
        return told

    @property
    def best(self) -> tuple[np.ndarray | None, float]:
        return self.best_genome, self.best_fitness

    def _track(self, population: np.ndarray, fitness: np.ndarray) -> None:
        key = np.where(np.isfinite(fitness), fitness, np.inf)
        i = int(np.argmin(key))  # the first of equal bests
        if np.isfinite(key[i]) and key[i] < self.best_fitness:
            self.best_fitness = float(key[i])
            self.best_genome = population[i].copy()
            self.best_generation = self.generation

    def _best_state(self) -> dict:
        return {"generation": self.generation, "best_fitness": self.best_fitness,
                "best_generation": self.best_generation, "worst_told": self.worst_told,
                "best_genome": None if self.best_genome is None else self.best_genome.copy()}

    def _load_best(self, state: dict) -> None:
        self.generation = int(state["generation"])
        self.best_fitness = float(state["best_fitness"])
        self.best_generation = int(state["best_generation"])
        self.worst_told = float(state.get("worst_told", -math.inf))
        best = state.get("best_genome")
        self.best_genome = (None if best is None or best.size == 0
                            else np.asarray(best, dtype=np.float64).copy())


def check_fitness(fitness, count: int) -> np.ndarray:
    fitness = np.asarray(fitness, dtype=np.float64)
    if fitness.shape != (count,):
        raise ValueError(f"tell() needs {count} fitness values, got shape {fitness.shape}")
    return fitness
