"""Evaluation on Ray: long-lived actors, each holding a compiled world and its batch.

``RayPool(episode, address=..., actors=..., threads=...)`` joins a Ray cluster (``address`` or the
``RAY_ADDRESS`` environment variable) or, with neither, starts one of its own in this process on
127.0.0.1 (no dashboard, usage statistics off) and stops it in ``close()``. ``simulate(genomes,
lights)`` splits a population into contiguous chunks, one per actor, and returns exactly what the
local batch returns: every simulation is independent and ``mujoco.batch`` is bit-identical to
stepping each alone, so the fitness values, and the history, do not depend on the backend, the
number of actors or their threads (tested).

Faults. Actors are created with unlimited restarts and their calls with unlimited retries (Ray's
defaults are at-most-once): a killed worker process is restarted (its ``__init__`` builds the world
again) and its chunk simulated again, identically. A lost cluster (no answer from Ray's control
store for ``LOST_AFTER_S``) raises ``RayLost`` with one line, well before Ray's own 60 s exit; the
run's checkpoint is intact and ``--resume`` continues it, locally or on Ray. An actor whose build
(``build_fingerprint``: the plugins' SHA-256, mujoco and aquaevo versions) differs from the
driver's is refused.

Ray is imported here only: plain local commands never import it.
"""

from __future__ import annotations

import os
import socket
import threading
import time

import numpy as np

from aquaevo._native import build_fingerprint

LOST_AFTER_S = 20.0  # no answer from the cluster this long: it is lost
POLL_S = 1.0


class RayError(Exception):
    """A problem with the Ray cluster, for the user (one line, no traceback)."""


class RayLost(RayError):
    pass


def _environment(own: bool) -> None:
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if own:  # every process of our own cluster on the loopback address (Ray's default is the
        # primary interface's)
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"


def _reachable(address: str, timeout: float = 5.0) -> None:
    """Refuse an address that is malformed or where nothing listens (ray.init would wait for
    minutes)."""
    if address == "auto":
        return
    if address.startswith("ray://"):
        raise RayError(f"--ray-address {address}: Ray Client addresses (ray://) are not "
                       f"supported; give the head node's GCS address HOST:PORT (e.g. "
                       f"10.0.0.5:6379) or auto")
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise RayError(f"--ray-address {address!r} is not HOST:PORT (e.g. 127.0.0.1:6379) or "
                       f"auto")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as err:
        raise RayError(f"no Ray cluster answers at {address} ({err.strerror or err}); start "
                       f"one with `ray start --head`, or leave --ray-address out to run on "
                       f"a Ray of this process's own") from None


def start_ray(address: str | None):
    """Join the cluster at ``address`` (or ``RAY_ADDRESS``), or start one of this process's own
    on 127.0.0.1; returns (the ray module, a function that stops what was started here). An
    already initialised Ray is used as it is."""
    address = address or os.environ.get("RAY_ADDRESS") or None
    _environment(own=address is None)
    import ray

    if ray.is_initialized():
        return ray, lambda: None
    if address is None:
        ray.init(address="local", include_dashboard=False, log_to_driver=False,
                 logging_level="ERROR", configure_logging=True)
        return ray, ray.shutdown
    _reachable(address)
    try:
        ray.init(address=address, log_to_driver=False, logging_level="ERROR")
    except (ConnectionError, ValueError, RuntimeError) as err:
        raise RayError(f"cannot join the Ray cluster at {address}: "
                       f"{str(err).splitlines()[0]}") from None
    return ray, lambda: None


class _Worker:
    """A Ray actor: one compiled world and its batch (``Evaluator``), on ``threads`` threads."""

    def __init__(self, episode, threads: int) -> None:
        import aquaevo  # noqa: F401  (registers the plugins in this process)
        from aquaevo.evaluate import Evaluator

        self.evaluator = Evaluator(episode, threads=threads)

    def fingerprint(self) -> str:
        return build_fingerprint()

    def pid(self) -> int:
        return os.getpid()

    def simulate(self, genomes: np.ndarray, lights: np.ndarray | None):
        return self.evaluator._simulate(genomes, lights)


class RayPool:
    """Evaluation on Ray actors; see the module docstring."""

    def __init__(self, episode, *, address: str | None = None, actors: int | None = None,
                 threads: int = 1) -> None:
        address = address or os.environ.get("RAY_ADDRESS") or None
        self.ray, self._stop = start_ray(address)
        ray = self.ray
        self.where = address or "this process's own Ray (127.0.0.1)"
        cpus = int(ray.cluster_resources().get("CPU", 0))
        free = int(ray.available_resources().get("CPU", 0))
        n = actors if actors is not None else max(1, cpus // threads)
        if n * threads > free:
            self.close()
            raise RayError(f"{n} Ray actors of {threads} threads need {n * threads} CPUs, but "
                           f"the cluster at {self.where} has {free} free (of {cpus}): ask for "
                           f"at most {max(free // threads, 0)} actors (--ray-actors) of "
                           f"{threads} threads (--threads)")
        worker = ray.remote(_Worker).options(num_cpus=threads, max_restarts=-1,
                                              max_task_retries=-1)
        self.threads = threads
        self.actors = [worker.remote(episode, threads) for _ in range(n)]
        mine = build_fingerprint()
        theirs = self._get([a.fingerprint.remote() for a in self.actors])
        for fp in theirs:
            if fp != mine:
                self.close()
                raise RayError(f"a Ray actor runs another build of aquaevo ({fp}) than this "
                               f"process ({mine}); install the same aquaevo and mujoco on "
                               f"every node")

    def pids(self) -> list[int]:
        """The actors' process ids (for tests that kill them)."""
        return self._get([a.pid.remote() for a in self.actors])

    def simulate(self, genomes: np.ndarray, lights: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        chunks = [c for c in np.array_split(np.arange(len(genomes)), len(self.actors)) if len(c)]
        refs = [a.simulate.remote(genomes[c], None if lights is None else lights[c])
                for a, c in zip(self.actors, chunks, strict=False)]
        parts = self._get(refs)
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))

    def _alive(self) -> bool:
        """Whether Ray's control store answers (asked in a thread: it may hang)."""
        box: list = []

        def ask():
            try:
                box.append(bool(self.ray.nodes()))
            except Exception:
                box.append(False)

        t = threading.Thread(target=ask, daemon=True)
        t.start()
        t.join(5.0)
        return bool(box and box[0])

    def _get(self, refs: list):
        ray = self.ray
        silent_since = time.monotonic()
        pending = list(refs)
        while pending:
            _, pending = ray.wait(pending, num_returns=len(pending), timeout=POLL_S)
            if not pending:
                break
            if self._alive():
                silent_since = time.monotonic()
            elif time.monotonic() - silent_since > LOST_AFTER_S:
                raise RayLost(f"lost the Ray cluster ({self.where}): no answer for "
                              f"{LOST_AFTER_S:.0f} s")
        try:
            return ray.get(refs)
        except ray.exceptions.RayError as err:
            raise RayLost(f"the Ray cluster ({self.where}) failed: "
                          f"{str(err).strip().splitlines()[0]}") from None

    def close(self) -> None:
        """Stop the Ray this pool started (a joined cluster stays)."""
        for a in getattr(self, "actors", []):
            self.ray.kill(a)
        self.actors = []
        self._stop()
        self._stop = lambda: None
