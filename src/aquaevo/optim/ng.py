"""Any optimizer of nevergrad's registry (e.g. "DE", "TwoPointsDE", "NGOpt", "PSO") behind our
ask/tell: a generation asks ``population`` candidates of nevergrad (its ``num_workers``) and tells
them all back. The search space is an unbounded ``ng.p.Array`` of n genes starting at 0 with
mutation scale ``sigma``; nevergrad draws from the parametrization's own ``RandomState`` seeded by
the run's seed. Some of nevergrad's optimizers (lognormal mutations, some meta-optimizers) also
draw from NumPy's legacy global generator, and importing nevergrad advances it: here nevergrad is
imported under a fixed global state, and every construction, ask and tell runs with a global state
of the optimizer's own (seeded by the run's seed, kept in its state), the caller's put back after,
so that runs neither depend on nor disturb the global state. Diverged (+inf) fitness is told as a
finite worst value. A name is tried once on a tiny problem before a run starts (built, asked,
told and pickled), so that one that cannot run here (a missing optional package, no support for
parallel candidates, not picklable) is refused in one line, not mid-run. State: the nevergrad
optimizer and the private global state pickled (protocol 5) as one byte array.
"""

from __future__ import annotations

import contextlib
import difflib
import functools
import io
import math
import pickle
import warnings
from dataclasses import dataclass, field

import numpy as np

from aquaevo.optim.base import BestTracker, check_fitness


@dataclass(frozen=True)
class NevergradSettings:
    optimizer: str = field(default="DE", metadata={
        "unit": "-", "valid": "a name of nevergrad.optimizers.registry",
        "doc": "nevergrad's optimizer"})
    population: int = field(default=30, metadata={
        "unit": "-", "valid": ">= 1", "doc": "candidates a generation (nevergrad's num_workers)"})
    sigma: float = field(default=0.5, metadata={
        "unit": "-", "valid": "> 0",
        "doc": "the parametrization's mutation scale (as the GA's init_sigma)"})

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
        """The name is in nevergrad's registry and runs here with this population."""
        _check(self.optimizer, self.population)


@contextlib.contextmanager
def _global_numpy(box: list):
    """NumPy's legacy global generator set to ``box[0]`` inside, the caller's restored after
    (``box[0]`` then holds where ours got to)."""
    saved = np.random.get_state()  # noqa: NPY002
    np.random.set_state(box[0])  # noqa: NPY002
    try:
        yield
    finally:
        box[0] = np.random.get_state()  # noqa: NPY002
        np.random.set_state(saved)  # noqa: NPY002


@contextlib.contextmanager
def _quiet():
    """nevergrad's warnings and prints (e.g. of optional packages) kept off the terminal."""
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        yield


def _registry():
    import sys

    if "nevergrad" not in sys.modules:  # its import draws from the global generator
        with _global_numpy([np.random.RandomState(0).get_state()]), _quiet():
            import nevergrad  # noqa: F401
    import nevergrad as ng

    return ng.optimizers.registry


def _build(name: str, n: int, population: int, sigma: float, seed: int, budget: int | None):
    import nevergrad as ng

    param = ng.p.Array(init=np.zeros(n)).set_mutation(sigma=sigma)
    param.random_state = np.random.RandomState(np.random.SeedSequence(seed).generate_state(4))
    opt = _registry()[name](parametrization=param, budget=budget, num_workers=population)
    if getattr(opt, "no_parallelization", False) and population > 1:
        raise ValueError("sequential")
    opt.enable_pickling()
    return opt


@functools.cache
def _check(name: str, population: int) -> None:
    registry = _registry()
    if name not in registry:
        close = difflib.get_close_matches(name, list(registry), n=4)
        raise ValueError(
            f"nevergrad.optimizer {name!r} is not in nevergrad's registry"
            + (f"; did you mean {', '.join(close)}?" if close else "")
            + f" ({len(registry)} names, e.g. DE, TwoPointsDE, NGOpt, PSO, OnePlusOne; list "
              "them with python -c 'import nevergrad; "
              "print(sorted(nevergrad.optimizers.registry))')")
    sequential = (f"nevergrad.optimizer {name!r} is sequential (one candidate at a time): "
                  f"nevergrad.population must be 1, got {population}")
    if population > 1 and getattr(registry[name], "no_parallelization", False):
        raise ValueError(sequential)
    problem = _trial(name, population)
    if problem is not None:
        kind, text = problem
        if text == "sequential" or (kind == "ValueError" and "parallel" in text.lower()):
            raise ValueError(sequential)
        raise ValueError(f"nevergrad.optimizer {name!r} cannot run here: {kind}: {text}")


def _trial(name: str, population: int) -> tuple[str, str] | None:
    """Build, ask, tell and pickle ``name`` on a tiny problem; (error type, its first line) or
    None. What a failed optimizer leaves behind is collected here, with the errors that some
    raise from ``__del__`` kept off the terminal."""
    import gc
    import sys

    box = [np.random.RandomState(0).get_state()]
    problem = None
    hook, sys.unraisablehook = sys.unraisablehook, lambda *_: None
    try:
        with _global_numpy(box), _quiet():
            opt = _build(name, 3, population, 0.5, 0, 4 * population)
            for _ in range(2):
                cands = [opt.ask() for _ in range(population)]
                for c in cands:
                    opt.tell(c, float(np.sum(c.value ** 2)))
            pickle.loads(pickle.dumps(opt, protocol=5))
    except Exception as err:
        text = str(err).strip()
        problem = (type(err).__name__, text.splitlines()[0] if text else "")
    finally:
        opt = cands = None
        try:
            gc.collect()
        finally:
            sys.unraisablehook = hook
    return problem


class Nevergrad(BestTracker):
    def __init__(self, n: int, settings: NevergradSettings | None = None, *, seed: int = 0,
                 budget: int | None = None) -> None:
        self.n, self.settings = n, settings or NevergradSettings()
        self.settings.check()
        s = self.settings
        self._numpy = [np.random.RandomState(
            np.random.SeedSequence([seed, 0x6E67]).generate_state(4)).get_state()]
        with _global_numpy(self._numpy), _quiet():
            self.opt = _build(s.optimizer, n, s.population, s.sigma, seed, budget)
        self.population = s.population
        self.generation = 0
        self._asked = None

    def ask(self) -> np.ndarray:
        if self._asked is None:
            with _global_numpy(self._numpy), _quiet():
                self._asked = [self.opt.ask() for _ in range(self.population)]
        return np.array([c.value for c in self._asked], dtype=np.float64)

    def tell(self, fitness) -> None:
        if self._asked is None:
            raise RuntimeError("tell() before ask()")
        fitness = check_fitness(fitness, len(self._asked))
        self._track(np.array([c.value for c in self._asked], dtype=np.float64), fitness)
        with _global_numpy(self._numpy), _quiet():
            for c, f in zip(self._asked, self._told(fitness).tolist(), strict=True):
                self.opt.tell(c, f)
        self._asked = None
        self.generation += 1

    def state_dict(self) -> dict:
        if self._asked is not None:
            raise RuntimeError("state_dict() between ask() and tell()")
        blob = pickle.dumps((self.opt, self._numpy[0]), protocol=5)
        return {**self._best_state(), "n": self.n, "optimizer": self.settings.optimizer,
                "pickle": np.frombuffer(blob, np.uint8)}

    def load_state_dict(self, state: dict) -> None:
        if int(state["n"]) != self.n or state["optimizer"] != self.settings.optimizer:
            raise ValueError("the saved nevergrad state was made for another genome size or "
                             "optimizer")
        with _quiet():
            saved = pickle.loads(np.asarray(state["pickle"], np.uint8).tobytes())
        if isinstance(saved, tuple):
            self.opt, self._numpy[0] = saved
        else:  # the first version pickled the optimizer alone (its global state: the seed's)
            self.opt = saved
        self._load_best(state)
        self._asked = None
