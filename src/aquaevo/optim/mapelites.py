"""``[optimizer] kind = "map-elites"``: a map of body plans (quality diversity) on pyribs.

CMA-ME (Fontaine et al. 2020): a grid archive over two descriptors of each genome's body, filled
by ``emitters`` evolution-strategy emitters, each a separable CMA-ES (``es = "sep_cma_es"``,
or ``"lm_ma_es"``: a limited-memory one; full CMA-ES is refused above its size limit, as for
``kind = "cmaes"``) ranked by improvement of the archive (``ranker = "2imp"``). pyribs maximises:
it is told -fitness; a diverged genome is told -1e30, below every cell's first threshold, so it
never enters the archive.

Beside them, optionally (``mutation_batch > 0``), MAP-Elites' own variation: a Gaussian emitter
(pyribs ``GaussianEmitter``) that mutates elites drawn uniformly from the archive, the body's
genes by ``mutation_sigma`` and the brain's by ``mutation_brain_sigma`` (0: the elite's brain
kept). The evolution strategies tune a body plan's brain; their steps rarely flip a plan's
discrete genes (a bending, a fin, the number of segments, each a threshold of one gene), which
this emitter's larger steps on the body alone do, so that other plans enter the archive with a
brain that already swims.

The descriptors come from the run (a function of the genomes: by default the body's fineness
ratio and the share of its length that bends, or its number of segments and the share of its
joints that bend up and down, ``aquaevo.creature.morphology.descriptors``), so the optimizer
knows nothing of MuJoCo. State: the pyribs scheduler (archive and emitters, their generators
inside) pickled as one byte array, so that a run resumes to the same archive.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from aquaevo.optim.base import DIVERGED, BestTracker, Sampler, check_fitness

ES = ("sep_cma_es", "lm_ma_es")
# each descriptor an archive may have on an axis, and the settings key of its range
RANGES = {"fineness": "fineness_range", "bending_share": "bending_range",
          "segments": "segments_range", "vertical_share": "vertical_range"}


@dataclass(frozen=True)
class MapElitesSettings:
    population: int = field(default=20, metadata={
        "unit": "-", "valid": ">= 1; population - mutation_batch a multiple of emitters",
        "doc": "genomes a generation, split evenly among the emitters"})
    emitters: int = field(default=2, metadata={
        "unit": "-", "valid": ">= 1", "doc": "pyribs emitters"})
    sigma0: float = field(default=0.3, metadata={
        "unit": "-", "valid": "> 0", "doc": "each emitter's initial step size"})
    es: str = field(default="sep_cma_es", metadata={
        "unit": "-", "valid": '"sep_cma_es" or "lm_ma_es"',
        "doc": "the emitters' evolution strategy"})
    ranker: str = field(default="2imp", metadata={
        "unit": "-", "valid": '"2imp", "imp", "obj", "2obj", "rd" or "2rd"',
        "doc": "the emitters' pyribs ranker (2imp, CMA-ME's: improvement of the archive, new "
               "cells first)"})
    cells: tuple[int, int] = field(default=(10, 10), metadata={
        "unit": "-", "valid": "two integers >= 1",
        "doc": "the grid's cells along the first and the second descriptor"})
    descriptors: tuple[str, str] = field(default=("fineness", "bending_share"), metadata={
        "unit": "-", "valid": 'two of "fineness", "bending_share", "segments", "vertical_share"',
        "doc": "the archive's two axes: the body's shape (fineness, bending_share) or its plan "
               "(segments, vertical_share)"})
    fineness_range: tuple[float, float] = field(default=(2.0, 26.0), metadata={
        "unit": "-", "valid": "[lo, hi], lo < hi",
        "doc": "the fineness axis's range (a body outside is put in the nearest edge cell)"})
    bending_range: tuple[float, float] = field(default=(0.0, 1.0), metadata={
        "unit": "-", "valid": "[lo, hi], lo < hi", "doc": "the bending_share axis's range"})
    segments_range: tuple[float, float] = field(default=(1.5, 8.5), metadata={
        "unit": "-", "valid": "[lo, hi], lo < hi",
        "doc": "the segments axis's range (7 cells: one a number of segments)"})
    vertical_range: tuple[float, float] = field(default=(-0.1, 1.1), metadata={
        "unit": "-", "valid": "[lo, hi], lo < hi",
        "doc": "the vertical_share axis's range: five cells of 0.24 centred on 0.02 ... 0.98, "
               "none of whose edges a share of 2-8 joints can fall on"})
    mutation_batch: int = field(default=0, metadata={
        "unit": "-", "valid": "0 to population - 1",
        "doc": "genomes a generation (out of population) that mutate the archive's elites; 0: "
               "none"})
    mutation_sigma: float = field(default=1.0, metadata={
        "unit": "-", "valid": "> 0",
        "doc": "the body genes' step (a gene's unit: tanh's argument)"})
    mutation_brain_sigma: float = field(default=0.0, metadata={
        "unit": "-", "valid": ">= 0", "doc": "the brain genes' step; 0: the elite's brain kept"})
    screen_half_dt: bool = field(default=False, metadata={
        "unit": "-", "doc": "a genome that would enter the archive is first re-simulated at dt/2, "
                            "and kept out of it (told as diverged) when its fitness changes by "
                            "more than the convergence criterion's 3 %"})

    def __post_init__(self) -> None:
        for name in ("population", "emitters"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"map_elites.{name} must be an integer >= 1, got {v!r}")
        v = self.mutation_batch
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < self.population:
            raise ValueError(f"map_elites.mutation_batch must be an integer in [0, population = "
                             f"{self.population}), got {v!r}")
        if (self.population - self.mutation_batch) % self.emitters:
            raise ValueError(f"map_elites.population - map_elites.mutation_batch "
                             f"({self.population - self.mutation_batch}) must be a multiple of "
                             f"map_elites.emitters ({self.emitters})")
        for name, least in (("sigma0", False), ("mutation_sigma", False),
                            ("mutation_brain_sigma", True)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v < 0 or (v == 0 and not least):
                raise ValueError(f"map_elites.{name} must be a number {'>=' if least else '>'} "
                                 f"0, got {v!r}")
        if not isinstance(self.screen_half_dt, bool):
            raise ValueError(f"map_elites.screen_half_dt must be true or false, got "
                             f"{self.screen_half_dt!r}")
        if self.es not in ES:
            raise ValueError(f"map_elites.es must be one of {', '.join(ES)}, got {self.es!r}")
        if self.ranker not in ("2imp", "imp", "obj", "2obj", "rd", "2rd"):
            raise ValueError(f"map_elites.ranker must be a pyribs ranker (2imp, imp, obj, 2obj, "
                             f"rd, 2rd), got {self.ranker!r}")
        cells = tuple(self.cells)
        if len(cells) != 2 or not all(isinstance(c, int) and not isinstance(c, bool) and c >= 1
                                      for c in cells):
            raise ValueError(f"map_elites.cells must be two integers >= 1, got {self.cells!r}")
        object.__setattr__(self, "cells", cells)
        names = tuple(self.descriptors) if isinstance(self.descriptors, list | tuple) else ()
        if len(names) != 2 or len(set(names)) != 2 or not set(names) <= set(RANGES):
            raise ValueError(f"map_elites.descriptors must be two different names of "
                             f"{', '.join(RANGES)}, got {self.descriptors!r}")
        object.__setattr__(self, "descriptors", names)
        for name in RANGES.values():
            v = tuple(getattr(self, name))
            if len(v) != 2 or not all(isinstance(x, int | float) and math.isfinite(x)
                                      for x in v) or not v[0] < v[1]:
                raise ValueError(f"map_elites.{name} must be two numbers lo < hi, got "
                                 f"{getattr(self, name)!r}")
            object.__setattr__(self, name, (float(v[0]), float(v[1])))

    @property
    def ranges(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The two axes' ranges, in the order of ``descriptors``."""
        return tuple(getattr(self, RANGES[n]) for n in self.descriptors)


class MapElites(BestTracker):
    """CMA-ME over genomes of ``n`` genes, the first ``body_genes`` the body's (the mutation
    emitter's ``mutation_sigma``; default: all of them); ``describe(genomes) -> (P, 2)`` their
    descriptors."""

    def __init__(self, n: int, settings: MapElitesSettings, *, seed: int, sampler: Sampler,
                 describe: Callable[[np.ndarray], np.ndarray],
                 body_genes: int | None = None) -> None:
        from ribs.archives import GridArchive
        from ribs.emitters import EvolutionStrategyEmitter, GaussianEmitter
        from ribs.schedulers import Scheduler

        self.n, self.settings, self.describe = n, settings, describe
        # (the mutation emitter's seed last: the others' are those of a run without it)
        seeds = np.random.SeedSequence([seed, 0x9E1]).generate_state(settings.emitters + 3)
        rng = np.random.default_rng(int(seeds[0]))
        x0 = sampler(rng, 1, n)[0]  # the emitters start at one draw of the initial distribution
        # learning_rate 1: a cell's threshold is its elite's objective (MAP-Elites' rule, CMA-ME),
        # and a diverged genome (told -DIVERGED) is below the first threshold: never inserted
        archive = GridArchive(solution_dim=n, dims=list(settings.cells),
                              ranges=list(settings.ranges),
                              learning_rate=1.0, threshold_min=-DIVERGED / 2,
                              seed=int(seeds[1]))
        batch = (settings.population - settings.mutation_batch) // settings.emitters
        emitters = [EvolutionStrategyEmitter(archive, x0=x0, sigma0=settings.sigma0,
                                             ranker=settings.ranker, es=settings.es,
                                             batch_size=batch, seed=int(s))
                    for s in seeds[2:-1]]
        if settings.mutation_batch:
            k = n if body_genes is None else body_genes
            sigma = np.full(n, settings.mutation_brain_sigma)
            sigma[:k] = settings.mutation_sigma
            emitters.append(GaussianEmitter(archive, x0=x0, sigma=sigma,
                                            batch_size=settings.mutation_batch,
                                            seed=int(seeds[-1])))
        # genomes added one at a time: pyribs' batch insertion with a finite threshold_min
        # sets a cell's threshold to the mean of the batch's candidates for it, after which a
        # genome worse than the cell's elite can replace it (measured: a run's best genome lost
        # from its cell); one at a time, a cell's threshold is its elite's objective
        self.scheduler = Scheduler(archive, emitters, add_mode="single")
        self._asked: np.ndarray | None = None
        self._measures: np.ndarray | None = None

    @property
    def archive(self):
        return self.scheduler.archive

    def ask(self) -> np.ndarray:
        if self._asked is not None:
            raise RuntimeError("ask() twice without tell()")
        x = np.ascontiguousarray(self.scheduler.ask(), dtype=np.float64)
        self._asked, self._measures = x, np.asarray(self.describe(x), dtype=np.float64)
        return x.copy()

    def would_enter(self, fitness) -> np.ndarray:
        """(P,) bool: which genomes of the last ask() would improve their cell as the archive
        stands (an empty cell, or a better fitness than its elite's), given their ``fitness``;
        a superset of those tell() inserts, since two may aim at one cell."""
        if self._asked is None:
            raise RuntimeError("would_enter() without ask()")
        fitness = check_fitness(fitness, len(self._asked))
        occupied, data = self.archive.retrieve(self._measures)
        elite = np.where(occupied, data["objective"], -np.inf)
        return np.isfinite(fitness) & (-fitness > elite)

    def tell(self, fitness) -> None:
        if self._asked is None:
            raise RuntimeError("tell() without ask()")
        fitness = check_fitness(fitness, len(self._asked))
        objective = np.where(np.isfinite(fitness), -fitness, -DIVERGED)
        self.scheduler.tell(objective, self._measures)
        self._track(self._asked, fitness)
        self._asked = self._measures = None
        self.generation += 1

    def elites(self) -> dict[str, np.ndarray]:
        """The archive's cells holding a real elite (not a diverged genome): their grid indices
        (K, 2), descriptors (K, 2), fitness (K,) and genomes (K, n), in cell order."""
        data = self.archive.data(["index", "solution", "objective", "measures"])
        keep = data["objective"] > -DIVERGED
        order = np.argsort(data["index"][keep], kind="stable")
        index = data["index"][keep][order]
        grid = np.asarray(self.archive.int_to_grid_index(index) if len(index)
                          else np.zeros((0, 2)), dtype=int).reshape(-1, 2)
        return {"cell": grid, "measures": data["measures"][keep][order],
                "fitness": -data["objective"][keep][order],
                "genomes": data["solution"][keep][order].astype(np.float64)}

    def state_dict(self) -> dict:
        if self._asked is not None:
            raise RuntimeError("state_dict() between ask() and tell()")
        blob = pickle.dumps(self.scheduler, protocol=5)
        return {**self._best_state(), "n": self.n, "pickle": np.frombuffer(blob, np.uint8)}

    def load_state_dict(self, state: dict) -> None:
        if int(state["n"]) != self.n:
            raise ValueError("the saved MAP-Elites state was made for another genome size")
        self.scheduler = pickle.loads(np.asarray(state["pickle"], np.uint8).tobytes())
        self._load_best(state)
        self._asked = self._measures = None
