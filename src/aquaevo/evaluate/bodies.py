"""Evaluation of genomes that carry their body (``[morphology] evolve = true``).

Each genome is ``[body genes, brain genes]`` (``EpisodeSettings.body_of``): its body is decoded
to a chain and compiled into a world of its own. A population of different bodies cannot share
one compiled model, and ``mujoco.batch`` steps the data of one model, so here every genome's
episode runs on its own world's model, ``threads`` at a time (MuJoCo releases the GIL while it
steps), each a plain ``mj_step`` loop: the same numbers as ``evaluate_serial`` and as the
population batch of a fixed body (tested). Worlds are cached by body (the genes' bytes), so an
elite or a clone costs no compilation. A body that cannot be built scores +inf and is counted
(``refused``), never a crash.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np

from aquaevo._native import engine_timers_off
from aquaevo.evaluate.local import Evaluation, Reusing, check_genomes, evaluate_serial
from aquaevo.task.world import EpisodeSettings, World, build_world


class BodyEvaluator(Reusing):
    """Evaluates populations of genomes whose bodies evolve, on ``threads`` threads (or on a
    ``pool`` of Ray actors, each with a BodyEvaluator of its own: the same bits)."""

    def __init__(self, settings: EpisodeSettings, *, threads: int | None = None,
                 cache_bodies: int = 256, pool=None) -> None:
        self.pool = pool
        if not settings.morphology.evolve:
            raise ValueError("BodyEvaluator evaluates episodes whose body evolves "
                             "([morphology] evolve = true); use Evaluator")
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                    or threads < 1):
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        self.settings = settings
        self.threads = threads or os.cpu_count() or 1
        self.body_genes = settings.body_genes
        self._cache: dict[bytes, float] = {}
        self._cache_lights: bytes | None = None
        self._worlds: OrderedDict[bytes, World | None] = OrderedDict()
        self._cache_bodies = cache_bodies
        # distinct bodies (not genomes) that could not be built / were built, over this
        # evaluator's life, in this process (on Ray: in each actor)
        self.refused = 0
        self.compiled = 0

    @property
    def genome_size(self) -> int:
        return self.settings.genome_size

    @property
    def nstep(self) -> int:
        return self.settings.task.steps * self.settings.physics.substeps

    def world_of(self, genome: np.ndarray) -> World | None:
        """The world of a genome's body (cached), or None when the body cannot be built."""
        key = np.ascontiguousarray(genome[:self.body_genes]).tobytes()
        if key in self._worlds:
            self._worlds.move_to_end(key)
            return self._worlds[key]
        try:
            world = build_world(self.settings.body_of(genome)[0])
            self.compiled += 1
        except ValueError:
            world = None
            self.refused += 1
        self._worlds[key] = world
        while len(self._worlds) > self._cache_bodies:
            self._worlds.popitem(last=False)
        return world

    def _simulate(self, genomes: np.ndarray, lights=None) -> tuple[np.ndarray, np.ndarray]:
        if lights is not None:
            raise ValueError("bodies that evolve are evaluated on the task's one light")
        if self.pool is not None:
            return self.pool.simulate(genomes, None)
        worlds = [self.world_of(g) for g in genomes]
        n = self.body_genes

        def run(i: int) -> float:
            world = worlds[i]
            if world is None:
                return np.inf
            try:
                return evaluate_serial(genomes[i, n:], world)
            except mujoco.FatalError:  # MuJoCo refused the episode: diverged, as in the batch
                return np.inf

        with engine_timers_off(), ThreadPoolExecutor(min(self.threads, len(genomes))) as pool:
            fitness = np.array(list(pool.map(run, range(len(genomes)))), dtype=np.float64)
        diverged = ~np.isfinite(fitness)
        return np.where(diverged, np.inf, fitness), diverged

    def evaluate(self, genomes: np.ndarray, *, reuse: bool = True) -> Evaluation:
        """Fitness (P,) of genomes (P, body genes + brain genes) float64; with ``reuse`` a
        genome of the previous call keeps its fitness."""
        def simulate(batch: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
            return *self._simulate(batch), len(batch)

        return self._reusing(check_genomes(genomes, self.genome_size), None, reuse, simulate)

    def evaluate_multi(self, genomes, lights, *, reuse: bool = True) -> Evaluation:
        raise ValueError("a run whose bodies evolve trains on the task's one light (task.light); "
                         "n_lights and lights are not supported with [morphology] evolve = true")
