"""CMA-ES and separable CMA-ES from pycma (the ``cma`` package), behind our ask/tell.

pycma does the strategy (sampling, covariance, step size, its termination criteria). Ours, written
because pycma lacks it outside ``cma.fmin`` (which owns its loop): the IPOP restart loop around
ask/tell (Auger & Hansen 2005): when pycma's own criteria say the strategy has stopped (``stop()``:
tolx, tolfun, stagnation, ...) and restarts remain, a new strategy starts from a fresh draw of the
initial distribution with the population times ``incpopsize``. With no restarts left a stopped
strategy keeps being asked (the run's length is ``run.generations``).

Randomness: pycma draws from NumPy's global generator unless given ``randn``; here every number
comes from the optimizer's own ``numpy.random.Generator`` seeded by the run's seed (the global
state is neither read nor changed). Diverged (+inf) fitness reaches pycma as a finite worst value.

``kind = "sep-cmaes"`` is pycma's diagonal covariance (``CMA_diagonal``, Ros & Hansen 2008, with
its larger learning rates): O(n) memory and time a sample. Full ``cmaes`` stores n x n matrices
and decomposes them: refused above ``MAX_FULL_GENES`` genes (at 2,500: two matrices of 50 MB
each, C and its eigenvectors B, both in every checkpoint; ~0.1 s of linear algebra a generation on
2 cores; an eel's 4,563 genes: 0.4 s and 2 x 166 MB).

State: the pycma object, our generator and counters, pickled (protocol 5) as one byte array.
"""

from __future__ import annotations

import math
import pickle
from dataclasses import dataclass, field

import numpy as np

from aquaevo.optim.base import BestTracker, Sampler, check_fitness

MAX_FULL_GENES = 2500


MAX_BEST_OF = 10_000  # cmaes.init_best_of: generation 0's draws, each a genome in memory


@dataclass(frozen=True)
class CMAESSettings:
    sigma0: float = field(default=0.5, metadata={
        "unit": "-", "valid": "> 0", "doc": "initial step size (as the GA's init_sigma)"})
    population: int | None = field(default=None, metadata={
        "unit": "-", "valid": ">= 2, or unset", "doc": "lambda; unset: pycma's 4 + 3 ln(n)"})
    restarts: int = field(default=0, metadata={
        "unit": "-", "valid": ">= 0", "doc": "IPOP restarts (0: none)"})
    incpopsize: float = field(default=2.0, metadata={
        "unit": "-", "valid": ">= 1", "doc": "population factor at each restart"})
    init_sigma: float = field(default=0.5, metadata={
        "unit": "-", "valid": "> 0",
        "doc": "the initial mean: weights N(0, init_sigma^2), phases U[0, 2 pi)"})
    init_best_of: int = field(default=1, metadata={
        "unit": "-", "valid": f"1 to {MAX_BEST_OF:,}",
        "doc": "> 1: generation 0 is that many draws of the initial distribution, and the "
               "strategy starts at the best of them (1: at one draw)"})

    def __post_init__(self) -> None:
        for name in ("sigma0", "init_sigma", "incpopsize"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"cmaes.{name} must be a finite number > 0, got {v!r}")
        if self.incpopsize < 1:
            raise ValueError(f"cmaes.incpopsize must be >= 1, got {self.incpopsize!r}")
        p = self.population
        if p is not None and (isinstance(p, bool) or not isinstance(p, int) or p < 2):
            raise ValueError(f"cmaes.population must be an integer >= 2 (CMA-ES needs at "
                             f"least two samples to rank), or left out for pycma's default; "
                             f"got {p!r}")
        r = self.restarts
        if isinstance(r, bool) or not isinstance(r, int) or r < 0:
            raise ValueError(f"cmaes.restarts must be an integer >= 0, got {r!r}")
        b = self.init_best_of
        if isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= MAX_BEST_OF:
            raise ValueError(f"cmaes.init_best_of must be an integer in 1..{MAX_BEST_OF:,} "
                             f"(draws of generation 0), got {b!r}")


def check_size(kind: str, n: int) -> None:
    if kind == "cmaes" and n > MAX_FULL_GENES:
        raise ValueError(
            f"optimizer.kind = \"cmaes\" keeps an n x n covariance matrix; this genome has {n} "
            f"genes, more than its limit of {MAX_FULL_GENES}: use kind = \"sep-cmaes\" "
            f"(diagonal covariance, O(n))")


def default_population(n: int) -> int:
    return 4 + int(3 * math.log(n))  # pycma's default popsize


class _Normal:
    """pycma's ``randn(lam, n)`` from our own generator (picklable)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


class CMAES(BestTracker):
    """pycma's CMA-ES (``separable``: its diagonal variant) with IPOP restarts."""

    def __init__(self, n: int, settings: CMAESSettings | None = None, *, separable: bool,
                 seed: int = 0, sampler: Sampler) -> None:
        self.n, self.settings, self.separable = n, settings or CMAESSettings(), separable
        check_size("sep-cmaes" if separable else "cmaes", n)
        self.sampler = sampler
        self.rng = np.random.default_rng(seed)
        self.generation, self.restarts_done = 0, 0
        self.population = self.settings.population or default_population(n)
        self._asked = None
        self.es = None  # until generation 0 (the draws) is told, with init_best_of > 1
        if self.settings.init_best_of == 1:
            self._start()

    def _start(self, x0: np.ndarray | None = None) -> None:
        import cma

        if x0 is None:
            x0 = np.asarray(self.sampler(self.rng, 1, self.n), dtype=np.float64)[0]
        opts = {"popsize": self.population, "randn": _Normal(self.rng), "seed": math.nan,
                "CMA_diagonal": self.separable, "verbose": -9, "verb_log": 0, "verb_disp": 0,
                "maxiter": math.inf, "maxfevals": math.inf}
        self.es = cma.CMAEvolutionStrategy(x0, self.settings.sigma0, opts)

    def ask(self) -> np.ndarray:
        if self._asked is None:
            if self.es is None:  # generation 0: draws of the initial distribution
                draws = np.asarray(self.sampler(self.rng, self.settings.init_best_of, self.n),
                                   dtype=np.float64)
                self._asked = list(draws)
            else:
                self._asked = self.es.ask()
        return np.array(self._asked, dtype=np.float64)

    def tell(self, fitness) -> None:
        if self._asked is None:
            raise RuntimeError("tell() before ask()")
        fitness = check_fitness(fitness, len(self._asked))
        asked = np.array(self._asked, dtype=np.float64)
        self._track(asked, fitness)
        if self.es is None:  # start at the best draw
            told = self._told(fitness)
            self._start(asked[int(np.argmin(told))].copy())
            self._asked = None
            self.generation += 1
            return
        self.es.tell(self._asked, self._told(fitness).tolist())
        self._asked = None
        self.generation += 1
        if self.restarts_done < self.settings.restarts and self.stopped():
            self.restarts_done += 1
            self.population = int(round(self.population * self.settings.incpopsize))
            self._start()

    def stopped(self) -> dict:
        """pycma's termination criteria met now (empty: none)."""
        return {} if self.es is None else dict(self.es.stop())

    @property
    def sigma(self) -> float:
        return self.settings.sigma0 if self.es is None else float(self.es.sigma)

    def state_dict(self) -> dict:
        if self._asked is not None:
            raise RuntimeError("state_dict() between ask() and tell()")
        blob = pickle.dumps((self.es, self.rng, self.population, self.restarts_done),
                            protocol=5)
        return {**self._best_state(), "n": self.n, "separable": self.separable,
                "restarts_done": self.restarts_done, "population": self.population,
                "sigma": self.sigma, "pickle": np.frombuffer(blob, np.uint8)}

    def load_state_dict(self, state: dict) -> None:
        if int(state["n"]) != self.n or bool(state["separable"]) != self.separable:
            raise ValueError("the saved CMA-ES state was made for another genome size or kind")
        # (checkpoints of the first version also pickled the best genome: a fifth item, unused)
        self.es, self.rng, self.population, self.restarts_done = pickle.loads(
            np.asarray(state["pickle"], np.uint8).tobytes())[:4]
        self._load_best(state)
        self._asked = None
