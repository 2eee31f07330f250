"""Evaluating genomes: whole populations simulated natively on this machine (``mujoco.batch``).

``Evaluator.evaluate`` loads each genome into its simulation's ``userdata`` and steps the whole
population in MuJoCo's native thread pool (``mujoco.batch``): no Python runs per physics step. The
brain plugin drives the servos and accumulates eq. (4) in its plugin state; one ``mj_forward`` after
the last step adds the term for t = steps. Results are bit-identical to a serial loop over
``mj_step`` whatever the thread count (``mujoco.batch`` guarantees it; the tests check it).

A simulation that diverges (non-finite state, a speed beyond ``brain.max_speed``, a MuJoCo warning
of a bad qpos/qvel/qacc, or a MuJoCo error) scores ``+inf`` and is flagged; the others are
unaffected. MuJoCo's silent auto-reset is disabled in every world.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from aquaevo._native import engine_timers_off
from aquaevo.brain.reference import state_slices
from aquaevo.task.world import LIGHT_BODY, EpisodeSettings, World, build_world

_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                 mujoco.mjtWarning.mjWARN_BADQPOS)


def warned(data: mujoco.MjData) -> bool:
    """MuJoCo flagged a bad qpos, qvel or qacc in this simulation."""
    return any(data.warning[int(w)].number for w in _BAD_WARNINGS)


def batch_warned(batch: mj_batch.Batch) -> np.ndarray:
    """(nsim,) bool: MuJoCo flagged a bad qpos, qvel or qacc in each simulation of ``batch``."""
    out = np.zeros(batch.nsim, bool)
    for w in _BAD_WARNINGS:
        out |= np.asarray(batch.warning)[:, int(w), 1] > 0
    return out


@dataclass(frozen=True)
class Evaluation:
    fitness: np.ndarray  # (P,) eq. (4), +inf where diverged
    diverged: np.ndarray  # (P,) bool
    reused: np.ndarray  # (P,) bool: fitness taken from the previous call (same genome)
    episodes: int = 0  # episodes simulated for this call (reused genomes none; K lights: K a
    # genome; reference episodes such as motionless ones included)


def check_genomes(genomes: np.ndarray, size: int) -> np.ndarray:
    genomes = np.asarray(genomes)
    if genomes.ndim != 2 or genomes.shape[1] != size:
        raise ValueError(f"genomes must be a (P, {size}) array, got shape {genomes.shape}")
    if genomes.dtype != np.float64:
        raise ValueError(f"genomes must be float64, got {genomes.dtype}")
    if not np.all(np.isfinite(genomes)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(genomes), axis=1))[0])
        raise ValueError(f"genome {bad} holds a NaN or infinite value")
    return np.ascontiguousarray(genomes)


class Reusing:
    """What every evaluator shares: with ``reuse``, a genome identical to one of the previous
    call keeps its fitness (evaluation is deterministic) and is not simulated; the cache can be
    saved in a checkpoint. Needs ``genome_size`` and ``self._cache``, ``self._cache_lights``."""

    def _reusing(self, genomes: np.ndarray, lights: bytes | None, reuse: bool,
                 simulate) -> Evaluation:
        """``simulate(genomes) -> (fitness, diverged)`` on the genomes not known from the previous
        call on the same lights; the cache then holds this call's population (bounded)."""
        if lights != self._cache_lights:
            self._cache, self._cache_lights = {}, lights
        keys = [g.tobytes() for g in genomes]
        known = np.array([reuse and k in self._cache for k in keys], bool)
        fitness = np.empty(len(genomes))
        diverged = np.zeros(len(genomes), bool)
        todo = np.flatnonzero(~known)
        episodes = 0
        if len(todo):
            f, dv, episodes = simulate(genomes[todo])
            fitness[todo], diverged[todo] = f, dv
        for i in np.flatnonzero(known):
            fitness[i] = self._cache[keys[i]]
            diverged[i] = not np.isfinite(fitness[i])
        self._cache = dict(zip(keys, fitness.tolist(), strict=True))
        return Evaluation(fitness, diverged, known, episodes)

    def cache_state(self) -> dict:
        """What ``reuse`` knows (the last call's genomes and fitness, and its lights), for a
        checkpoint: a resumed run then reuses (and counts) exactly what an undisturbed one does."""
        genomes = [np.frombuffer(k, np.float64) for k in self._cache]
        return {"genomes": np.array(genomes).reshape(len(genomes), self.genome_size),
                "fitness": np.array(list(self._cache.values()), np.float64),
                "lights": None if self._cache_lights is None else
                np.frombuffer(self._cache_lights, np.float64).reshape(-1, 3).tolist()}

    def load_cache_state(self, state: dict) -> None:
        genomes = np.asarray(state["genomes"], np.float64).reshape(-1, self.genome_size)
        self._cache = dict(zip((g.tobytes() for g in genomes),
                               np.asarray(state["fitness"], np.float64).tolist(), strict=True))
        self._cache_lights = (None if state["lights"] is None else
                              np.asarray(state["lights"], np.float64).tobytes())


class Evaluator(Reusing):
    """Evaluates populations of genomes for one world, on ``threads`` threads (default: all)."""

    def __init__(self, settings: EpisodeSettings | None = None, *, threads: int | None = None,
                 world: World | None = None, pool=None) -> None:
        """``pool``: where the simulations run instead of this process's batch (e.g.
        ``aquaevo.evaluate.ray.RayPool``: ``pool.simulate(genomes, lights)`` returns what
        ``_simulate`` does, bit for bit); reuse and counting stay here."""
        self.pool = pool
        self.world = world or build_world(settings)
        self.settings = self.world.settings
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                    or threads < 1):
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        self.threads = threads or os.cpu_count() or 1
        self._batch: mj_batch.Batch | None = None
        self._cache: dict[bytes, float] = {}  # genome bytes -> fitness, of the last call only
        self._cache_lights: bytes | None = None  # the lights the cache holds (None: task.light)
        self._slices = state_slices(self.settings.creature.n_actuators,
                                    self.settings.layout.n_out)
        self._light_mocap = light_mocap(self.world.model)

    @property
    def genome_size(self) -> int:
        return self.world.layout.size

    @property
    def nstep(self) -> int:
        return self.settings.task.steps * self.settings.physics.substeps

    def _get_batch(self, n: int) -> mj_batch.Batch:
        if self._batch is None or self._batch.nsim != n:
            self._batch = mj_batch.Batch(self.world.model, nsim=n,
                                         nthread=min(self.threads, n))
        return self._batch

    def _simulate(self, genomes: np.ndarray, lights: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """(fitness, diverged) of each genome, with its light (one row each) or the world's."""
        if self.pool is not None:
            return self.pool.simulate(genomes, lights)
        n = len(genomes)
        batch = self._get_batch(n)
        batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)  # (resets mocap_pos: set lights after)
        batch.bind("userdata")[:] = genomes
        if lights is not None:
            batch.bind("mocap_pos")[:, self._light_mocap, :] = lights
        failed = np.zeros(n, bool)
        with engine_timers_off():  # (they only time the stages: no result changes)
            try:
                batch.step(nstep=self.nstep)
            except mj_batch.SimulationError as err:  # MuJoCo raised in some simulations
                failed[err.ids] = True
            try:
                batch.forward()  # the control step at t = steps: adds its term of eq. (4)
            except mj_batch.SimulationError as err:
                failed[err.ids] = True
        state = batch.bind("plugin_state")[:, self.world.brain_state]
        fitness = state[:, self._slices["fitness"]].copy()
        flagged = state[:, self._slices["diverged"]] != 0
        qpos = batch.bind("qpos")
        diverged = failed | flagged | batch_warned(batch) | ~np.isfinite(fitness) | \
            ~np.all(np.isfinite(qpos), axis=1)
        return np.where(diverged, np.inf, fitness), diverged

    def evaluate(self, genomes: np.ndarray, *, reuse: bool = True) -> Evaluation:
        """Fitness (P,) of genomes (P, n) float64. With ``reuse``, a genome identical to one of
        the previous call keeps its fitness (evaluation is deterministic) and is not simulated."""
        def simulate(batch: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
            return *self._simulate(batch), len(batch)

        return self._reusing(check_genomes(genomes, self.genome_size), None, reuse, simulate)

    def evaluate_multi(self, genomes: np.ndarray, lights, *, reuse: bool = True) -> Evaluation:
        """Fitness over several lights (K, 3): with K = 1 eq. (4) for that light; with more, the
        mean over the lights of eq. (4) divided by that light's motionless fitness (a motionless
        genome simulated in the same batch), so that near and far lights weigh alike. A genome
        diverged on any light scores +inf. With ``reuse``, a genome of the previous call on the
        same lights keeps its fitness."""
        from aquaevo.task.lights import motionless_genome

        lights = np.asarray(lights, dtype=np.float64)

        def simulate(batch: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
            if len(lights) == 1:
                f, dv = self.evaluate_lights(batch, lights)
                return np.where(dv[:, 0], np.inf, f[:, 0]), dv[:, 0], len(batch)
            f, dv = self.evaluate_lights(
                np.vstack([batch, motionless_genome(self.world.layout)[None]]), lights)
            dv = dv[:-1].any(axis=1)
            return (np.where(dv, np.inf, np.mean(f[:-1] / f[-1][None, :], axis=1)), dv,
                    (len(batch) + 1) * len(lights))

        return self._reusing(check_genomes(genomes, self.genome_size), lights.tobytes(), reuse,
                             simulate)

    def evaluate_lights(self, genomes: np.ndarray, lights) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (4) of every genome (P, n) with every light (K, 3), m: fitness and diverged, each
        (P, K), from one batch of P x K simulations, each with its own light (bit-identical to
        worlds built with ``task.light`` at each light; no reuse)."""
        genomes = check_genomes(genomes, self.genome_size)
        lights = np.asarray(lights, dtype=np.float64)
        if lights.ndim != 2 or lights.shape[1] != 3 or not np.all(np.isfinite(lights)):
            raise ValueError(f"lights must be a (K, 3) array of finite positions (m), got shape "
                             f"{lights.shape}")
        p, k = len(genomes), len(lights)
        f, dv = self._simulate(np.repeat(genomes, k, axis=0), np.tile(lights, (p, 1)))
        return f.reshape(p, k), dv.reshape(p, k)


def light_mocap(model: mujoco.MjModel) -> int:
    """The mocap index of the world's light body (see task.world.LIGHT_BODY)."""
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, LIGHT_BODY)
    return int(model.body_mocapid[body])


def evaluate(genomes: np.ndarray, settings: EpisodeSettings | None = None, *,
             threads: int | None = None) -> np.ndarray:
    """Fitness (P,) of eq. (4) for genomes (P, n) float64; diverged individuals score +inf."""
    return Evaluator(settings, threads=threads).evaluate(genomes, reuse=False).fitness


def evaluate_serial(genome: np.ndarray, world: World) -> float:
    """One episode with a plain MjData and mj_step: the reference the batch must equal."""
    model = world.model
    data = mujoco.MjData(model)
    data.userdata[:] = genome
    mujoco.mj_step(model, data, nstep=world.settings.task.steps * world.settings.physics.substeps)
    mujoco.mj_forward(model, data)
    s = state_slices(world.settings.creature.n_actuators, world.layout.n_out)
    state = data.plugin_state[world.brain_state]
    if state[s["diverged"]] or warned(data):
        return float("inf")
    return float(state[s["fitness"]])
