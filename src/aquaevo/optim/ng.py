"""Any optimizer of nevergrad's registry (e.g. "DE", "TwoPointsDE", "NGOpt", "PSO") behind our
ask/tell: a generation asks ``population`` candidates of nevergrad (its ``num_workers``) and tells
them all back. The search space is an unbounded ``ng.p.Array`` of n genes starting at 0 with
mutation scale ``sigma``; nevergrad draws from the parametrization's own ``RandomState`` seeded by
the run's seed. Diverged (+inf) fitness is told as a finite worst value. State: the nevergrad
optimizer pickled (protocol 5) as one byte array (nevergrad's own ``dump`` is a pickle too).
"""

from __future__ import annotations

import difflib
import math
import pickle
from dataclasses import dataclass

import numpy as np

from aquaevo.optim.base import BestTracker, check_fitness, finite_fitness


@dataclass(frozen=True)
class NevergradSettings:
    optimizer: str = "DE"  # a name of nevergrad.optimizers.registry
    population: int = 30  # candidates a generation (nevergrad's num_workers)
    sigma: float = 0.5  # the parametrization's mutation scale (the GA's init_sigma)

    def __post_init__(self) -> None:
        if not isinstance(self.optimizer, str) or not self.optimizer:
            raise ValueError(f"nevergrad.optimizer must be a name of nevergrad's registry, got "
                             f"{self.optimizer!r}")
        p = self.population
        if isinstance(p, bool) or not isinstance(p, int) or p < 1:
            raise ValueError(f"nevergrad.population must be an integer >= 1, got {p!r}")
        s = self.sigma
        if isinstance(s, bool) or not isinstance(s, int | float) or not math.isfinite(s) \
                or s <= 0:
            raise ValueError(f"nevergrad.sigma must be a finite number > 0, got {s!r}")

    def check(self) -> None:
        """The name is in nevergrad's registry and takes this population (imports nevergrad)."""
        registry = _registry()
        if self.optimizer not in registry:
            close = difflib.get_close_matches(self.optimizer, list(registry), n=4)
            raise ValueError(
                f"nevergrad.optimizer {self.optimizer!r} is not in nevergrad's registry"
                + (f"; did you mean {', '.join(close)}?" if close else "")
                + f" ({len(registry)} names, e.g. DE, TwoPointsDE, NGOpt, PSO, OnePlusOne; "
                  "list them with python -c 'import nevergrad; "
                  "print(sorted(nevergrad.optimizers.registry))')")
        if self.population > 1 and getattr(registry[self.optimizer], "no_parallelization",
                                           False):
            raise ValueError(f"nevergrad.optimizer {self.optimizer!r} is sequential (one "
                             f"candidate at a time): nevergrad.population must be 1, got "
                             f"{self.population}")


def _registry():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import nevergrad as ng
    return ng.optimizers.registry


class Nevergrad(BestTracker):
    def __init__(self, n: int, settings: NevergradSettings | None = None, *, seed: int = 0,
                 budget: int | None = None) -> None:
        import nevergrad as ng

        self.n, self.settings = n, settings or NevergradSettings()
        self.settings.check()
        param = ng.p.Array(init=np.zeros(n)).set_mutation(sigma=self.settings.sigma)
        param.random_state = np.random.RandomState(np.random.SeedSequence(seed).generate_state(4))
        self.opt = _registry()[self.settings.optimizer](
            parametrization=param, budget=budget, num_workers=self.settings.population)
        self.population = self.settings.population
        self.generation = 0
        self._asked = None

    def ask(self) -> np.ndarray:
        if self._asked is None:
            self._asked = [self.opt.ask() for _ in range(self.population)]
        return np.array([c.value for c in self._asked], dtype=np.float64)

    def tell(self, fitness) -> None:
        if self._asked is None:
            raise RuntimeError("tell() before ask()")
        fitness = check_fitness(fitness, len(self._asked))
        self._track(np.array([c.value for c in self._asked], dtype=np.float64), fitness)
        for c, f in zip(self._asked, finite_fitness(fitness).tolist(), strict=True):
            self.opt.tell(c, f)
        self._asked = None
        self.generation += 1

    def state_dict(self) -> dict:
        if self._asked is not None:
            raise RuntimeError("state_dict() between ask() and tell()")
        return {**self._best_state(), "n": self.n, "optimizer": self.settings.optimizer,
                "pickle": np.frombuffer(pickle.dumps(self.opt, protocol=5), np.uint8)}

    def load_state_dict(self, state: dict) -> None:
        if int(state["n"]) != self.n or state["optimizer"] != self.settings.optimizer:
            raise ValueError("the saved nevergrad state was made for another genome size or "
                             "optimizer")
        self.opt = pickle.loads(np.asarray(state["pickle"], np.uint8).tobytes())
        self._load_best(state)
        self._asked = None
