"""The paper's real-coded genetic algorithm (Nakamura et al. 2009, section 4 and table 2).

Each generation, of a population of P = 20 (fitness minimised):
- elitism: the best ``elite`` (5) are kept unchanged;
- rank-based selection: the best ``parents`` (5) are copied ``copies`` (2) times each, and those
  P - elite - random (10) children are paired at random; each pair is crossed over with probability
  ``crossover_rate`` (0.9) by BLX-alpha, then every gene of every child mutates with probability
  ``mutation_rate`` (0.05) by adding N(0, mutation_sigma^2);
- the worst ``random`` (5) are replaced by new random individuals from the initial distribution.

The operators the paper leaves open are ours: BLX-alpha with alpha = 0.5 (Eshelman & Schaffer 1993:
each child gene uniform on [lo - alpha d, hi + alpha d], d = hi - lo, the two children drawn
independently); Gaussian mutation with an absolute sigma of 0.2; the initial distribution is
whatever sampler the caller gives (the experiment's: weights N(0, 0.5^2), phases U[0, 2 pi)).

It knows only flat float64 vectors and fitness values: ``ask() -> (P, n)``, ``tell(fitness)``,
``best``, ``state_dict()`` / ``load_state_dict()`` (which include the random generator's state).
A NaN or infinite fitness ranks last and never becomes the best.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from aquaevo.optim.base import BestTracker, Sampler, check_fitness


@dataclass(frozen=True)
class GASettings:
    population: int = field(default=20, metadata={
        "unit": "-", "valid": ">= elite + random, >= 1", "doc": "individuals per generation"})
    elite: int = field(default=5, metadata={
        "unit": "-", "valid": ">= 0", "doc": "the best, kept unchanged"})
    parents: int = field(default=5, metadata={
        "unit": "-", "valid": "1 to population (0 only without children)",
        "doc": "the best, whose genes make the children"})
    random: int = field(default=5, metadata={
        "unit": "-", "valid": ">= 0", "doc": "the worst, replaced by new random individuals"})
    crossover_rate: float = field(default=0.9, metadata={
        "unit": "-", "valid": "[0, 1]", "doc": "probability of crossover, per pair of children"})
    mutation_rate: float = field(default=0.05, metadata={
        "unit": "-", "valid": "[0, 1]", "doc": "probability of mutation, per gene of a child"})
    blx_alpha: float = field(default=0.5, metadata={
        "unit": "-", "valid": ">= 0", "doc": "BLX-alpha's extension of the parents' interval"})
    mutation_sigma: float = field(default=0.2, metadata={
        "unit": "-", "valid": ">= 0",
        "doc": "standard deviation of a gene's Gaussian mutation"})
    init_sigma: float = field(default=0.5, metadata={
        "unit": "-", "valid": ">= 0", "doc": "standard deviation of the initial weights"})

    def __post_init__(self) -> None:
        for name in ("population", "elite", "parents", "random"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"ga.{name} must be an integer >= 0, got {v!r}")
        for name in ("crossover_rate", "mutation_rate"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v <= 1:
                raise ValueError(f"ga.{name} must be a probability in [0, 1], got {v!r}")
        for name in ("blx_alpha", "mutation_sigma", "init_sigma"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v < 0:
                raise ValueError(f"ga.{name} must be a finite number >= 0, got {v!r}")
        if self.population < self.elite + self.random or self.population < 1:
            raise ValueError(
                f"ga.population ({self.population}) must be at least ga.elite + ga.random "
                f"({self.elite} + {self.random}) and at least 1")
        if self.children and self.parents < 1:
            raise ValueError("ga.parents must be >= 1 when there are children "
                             "(ga.population > ga.elite + ga.random)")
        if self.parents > self.population:
            raise ValueError(f"ga.parents ({self.parents}) must not exceed ga.population "
                             f"({self.population})")

    @property
    def children(self) -> int:
        return self.population - self.elite - self.random


def gaussian_sampler(sigma: float) -> Sampler:
    def sample(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
        return rng.normal(0.0, sigma, (count, n))

    return sample


def _rank(fitness: np.ndarray) -> np.ndarray:
    """Indices best first; NaN and +-inf last (a -inf is no better than a NaN), ties stable."""
    key = np.where(np.isfinite(fitness), fitness, np.inf)
    return np.argsort(key, kind="stable")


def blx_alpha(a: np.ndarray, b: np.ndarray, alpha: float, rng: np.random.Generator
              ) -> tuple[np.ndarray, np.ndarray]:
    """Two children of parents a, b (n,): each gene uniform on [lo - alpha d, hi + alpha d]."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    d = hi - lo
    low, high = lo - alpha * d, hi + alpha * d
    return rng.uniform(low, high), rng.uniform(low, high)


def gaussian_mutation(x: np.ndarray, rate: float, sigma: float, rng: np.random.Generator
                      ) -> np.ndarray:
    """x (m, n) with each gene, with probability ``rate``, plus N(0, sigma^2)."""
    mask = rng.random(x.shape) < rate
    return x + mask * rng.normal(0.0, sigma, x.shape)


class GA(BestTracker):
    """The paper's GA over genomes of ``n`` genes; see the module docstring."""

    def __init__(self, n: int, settings: GASettings | None = None, *, seed: int = 0,
                 sampler: Sampler | None = None) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"n (genes) must be an integer >= 1, got {n!r}")
        self.n = n
        self.settings = settings or GASettings()
        self.sampler = sampler or gaussian_sampler(self.settings.init_sigma)
        self.rng = np.random.default_rng(seed)
        self.generation = 0  # the generation ask() returns
        self._population = self._sample(self.settings.population)

    def _sample(self, count: int) -> np.ndarray:
        x = np.asarray(self.sampler(self.rng, count, self.n), dtype=np.float64)
        if x.shape != (count, self.n):
            raise ValueError(f"the sampler must return ({count}, {self.n}), got {x.shape}")
        return x

    def ask(self) -> np.ndarray:
        """The population to evaluate, (P, n) float64 (a copy)."""
        return self._population.copy()

    def tell(self, fitness: np.ndarray) -> None:
        """Fitness (P,) of the population of the last ask(); makes the next generation."""
        s = self.settings
        fitness = check_fitness(fitness, s.population)
        self._track(self._population, fitness)
        order = _rank(fitness)
        ranked = self._population[order]
        elite = ranked[: s.elite]
        children = np.empty((s.children, self.n))
        if s.children:
            copies = ranked[np.arange(s.children) % s.parents]
            copies = copies[self.rng.permutation(s.children)]  # random pairs
            for i in range(0, s.children - 1, 2):
                a, b = copies[i], copies[i + 1]
                if self.rng.random() < s.crossover_rate:
                    a, b = blx_alpha(a, b, s.blx_alpha, self.rng)
                children[i], children[i + 1] = a, b
            if s.children % 2:
                children[-1] = copies[-1]
            children = gaussian_mutation(children, s.mutation_rate, s.mutation_sigma, self.rng)
        fresh = self._sample(s.random)
        self._population = np.concatenate([elite, children, fresh])
        self.generation += 1

    def state_dict(self) -> dict:
        """Everything needed to continue exactly: arrays and plain values (JSON-able apart from
        the arrays)."""
        return {
            "n": self.n,
            "settings": asdict(self.settings),
            "generation": self.generation,
            "population": self._population.copy(),
            "best_genome": None if self.best_genome is None else self.best_genome.copy(),
            "best_fitness": self.best_fitness,
            "best_generation": self.best_generation,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        if state["n"] != self.n or GASettings(**state["settings"]) != self.settings:
            raise ValueError("the saved GA state was made with other settings or genome size")
        population = np.asarray(state["population"], dtype=np.float64)
        if population.shape != (self.settings.population, self.n):
            raise ValueError(f"the saved population has shape {population.shape}, expected "
                             f"{(self.settings.population, self.n)}")
        self._population = population.copy()
        self._load_best(state)
        self.rng.bit_generator.state = state["rng"]
