"""Evaluation on Ray: long-lived actors, each holding a compiled world and its batch.

``RayPool(episode, address=..., actors=..., threads=...)`` joins a Ray cluster (``address`` or the
``RAY_ADDRESS`` environment variable) or, with neither, starts one of its own in this process on
127.0.0.1 (no dashboard, usage statistics off) and stops it in ``close()``. ``simulate(genomes,
lights)`` splits a population into contiguous chunks, one per actor, and returns exactly what the
local batch returns: every simulation is independent and ``mujoco.batch`` is bit-identical to
stepping each alone, so the fitness values, and the history, do not depend on the backend, the
number of actors or their threads (tested).

Placement. The actors' CPUs are reserved at once in a placement group (one bundle of ``threads``
CPUs per actor): a request the cluster cannot place now (too few free CPUs, or no node with
``threads`` of them) is refused in one line after ``PLACE_S``, never left pending.

Faults. Actors restart and their calls are retried (Ray's defaults are at-most-once), up to
``RETRIES`` times: a killed worker process is restarted (its constructor builds the world again)
and its chunk simulated again, identically; a crash that repeats ends the run with one line. A
lost cluster (no answer from Ray's control store for ``LOST_AFTER_S``) raises ``RayLost`` with one
line, well before Ray's own exit 60 s after the loss; the run's checkpoint is intact and
``--resume`` continues it, locally or on Ray. An actor of another build is refused: it must report
the driver's ``build_fingerprint`` (the native plugins' and the package's Python files' SHA-256,
the mujoco version) and compute the driver's bits for one canary episode.

Ray is imported here only: plain local commands never import it.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from aquaevo._native import build_fingerprint

LOST_AFTER_S = 20.0  # no answer from the cluster this long: it is lost
POLL_S = 1.0
JOIN_S = 30.0  # joining a cluster: at most this long
PLACE_S = 10.0  # reserving the actors' CPUs: at most this long
RETRIES = 5  # restarts of an actor, and retries of a call, after a worker process died


class RayError(Exception):
    """A problem with the Ray cluster, for the user (one line, no traceback)."""


class RayLost(RayError):
    """The cluster went away (or never answered): Ray's own state may hang; exit without it."""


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


def _in_thread(fn, limit: float):
    """fn() in a daemon thread: (True, its result) or (False, None) after ``limit`` s; its
    exception is raised here."""
    box: list = []

    def run():
        try:
            box.append((True, fn()))
        except BaseException as err:  # noqa: BLE001  (handed over to the caller)
            box.append((False, err))

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(limit)
    if not box:
        return False, None
    ok, value = box[0]
    if not ok:
        raise value
    return True, value


TOKEN_ENV, TOKEN_PATH_ENV, MODE_ENV = "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH", "RAY_AUTH_MODE"
PROBE_S = 10.0  # asking a cluster whether it takes this machine's token: at most this long
TOKEN_HELP = ("run `ray get-auth-token` on the cluster's head node and give its output here as "
              f"{TOKEN_ENV}, or save it in ~/.ray/auth_token (or in a file named by "
              f"{TOKEN_PATH_ENV})")


def token_source() -> str | None:
    """Where Ray finds this machine's authentication token, in the order Ray reads them:
    ``RAY_AUTH_TOKEN``, the file ``RAY_AUTH_TOKEN_PATH`` names, ``~/.ray/auth_token``; None when
    there is none."""
    if os.environ.get(TOKEN_ENV, "").strip():
        return TOKEN_ENV
    named = os.environ.get(TOKEN_PATH_ENV)
    if named:
        return named if Path(named).expanduser().is_file() else None
    default = Path.home() / ".ray" / "auth_token"
    return str(default) if default.is_file() else None


def _use_token_if_any() -> str | None:
    """As ``ray start`` does for a head: with ``RAY_AUTH_MODE`` unset and a token where Ray looks
    for it, this driver presents it (a cluster without authentication ignores it). Returns the
    token's source."""
    named = os.environ.get(TOKEN_PATH_ENV)
    if named and not os.environ.get(TOKEN_ENV, "").strip() and \
            not Path(named).expanduser().is_file():  # Ray itself would abort the process
        raise RayError(f"{TOKEN_PATH_ENV}={named} names no file: put the cluster's token there, "
                       f"or unset {TOKEN_PATH_ENV}")
    source = token_source()
    if source is not None and os.environ.get(MODE_ENV) is None:
        os.environ[MODE_ENV] = "token"
        if "ray" in sys.modules:  # Ray caches its config: make it read the mode again
            try:
                from ray._raylet import Config

                Config.initialize("")
            except (ImportError, AttributeError):
                pass
    return source


@contextlib.contextmanager
def _stderr_captured():
    """File descriptor 2 into a temporary file for the block (Ray's C++ core logs there, not
    through Python); yields a function that returns what was written."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lambda: (tmp.seek(0), tmp.read().decode(errors="replace"))[1]
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)


def _refused_token(address: str, source: str | None) -> RayError:
    """The one line for a cluster that does not take this machine's token (or its lack)."""
    mode = os.environ.get(MODE_ENV)
    if mode is not None and mode.lower() == "disabled":
        return RayError(f"the Ray cluster at {address} wants an authentication token, but "
                        f"{MODE_ENV}=disabled here: unset {MODE_ENV} and give the cluster's "
                        f"token ({TOKEN_HELP})")
    if source is None:
        return RayError(f"the Ray cluster at {address} wants an authentication token, and this "
                        f"machine has none: {TOKEN_HELP}")
    return RayError(f"the Ray cluster at {address} refused this machine's authentication token "
                    f"(from {source}): it is not the cluster's; {TOKEN_HELP}")


def _check_token(address: str, source: str | None) -> None:
    """Ask the cluster's control store, before joining, whether it takes this machine's token
    (Ray's own join retries for 20 s and logs a screen of lines). Anything but a refused token
    is left to the join to report."""
    try:
        from ray._raylet import GcsClient
        from ray.exceptions import AuthenticationError
    except ImportError:
        return
    with _stderr_captured():
        try:
            _in_thread(lambda: GcsClient(address=address), PROBE_S)
        except AuthenticationError:
            raise _refused_token(address, source) from None
        except Exception:  # noqa: BLE001  (the join reports it)
            return


def start_ray(address: str | None):
    """Join the cluster at ``address`` (or ``RAY_ADDRESS``), or start one of this process's own
    on 127.0.0.1; returns (the ray module, a description, a function that stops what was started
    here). An already initialised Ray is used as it is. Joining presents this machine's
    authentication token when it has one (``token_source``); a cluster that wants another, or
    one where there is none, is refused in one line."""
    address = address or os.environ.get("RAY_ADDRESS") or None
    own = address is None
    saved = {k: os.environ.get(k) for k in ("RAY_USAGE_STATS_ENABLED",
                                            "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER")}
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if own:  # Ray's processes on the loopback address (its default is the primary interface's);
        # read by ray at import and by the processes it starts, then put back
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    try:
        if not own:
            _reachable(address)
            source = _use_token_if_any()  # before Ray reads its config at import
        import ray

        if ray.is_initialized():
            return ray, "the Ray this process had already joined", lambda: None
        if own:
            ray.init(address="local", include_dashboard=False, log_to_driver=False,
                     logging_level="ERROR", configure_logging=True)
            return ray, "this process's own Ray (127.0.0.1)", ray.shutdown
        if address != "auto":
            _check_token(address, source)

        def join():
            return ray.init(address=address, log_to_driver=False, logging_level="ERROR")

        with _stderr_captured() as logged:
            try:
                done, _ = _in_thread(join, JOIN_S)
            except ray.exceptions.AuthenticationError:
                raise _refused_token(address, source) from None
            except (ConnectionError, ValueError, RuntimeError) as err:
                if "InvalidAuthToken" in logged():
                    raise _refused_token(address, source) from None
                raise RayError(f"cannot join the Ray cluster at {address}: "
                               f"{str(err).strip().splitlines()[0]}") from None
        if not done:
            raise RayLost(f"no Ray cluster answered at {address} within {JOIN_S:.0f} s (is it a "
                          f"Ray head's GCS port?)")
        return ray, f"the Ray cluster at {address}", lambda: None
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def alive(ray) -> bool:
    """Whether Ray's control store answers (asked in a thread: on a dead store it hangs)."""
    try:
        ok, nodes = _in_thread(ray.nodes, 5.0)
    except Exception:
        return False
    return bool(ok and nodes)


def wait_all(ray, refs: list, where: str, num_returns: int | None = None):
    """ray.wait for ``num_returns`` (default all) of refs, checking that the cluster answers;
    (ready, pending). RayLost after LOST_AFTER_S without an answer."""
    silent_since = time.monotonic()
    want = len(refs) if num_returns is None else num_returns
    ready, pending = [], list(refs)
    while len(ready) < want:
        got, pending = ray.wait(pending, num_returns=min(want - len(ready), len(pending)),
                                timeout=POLL_S)
        ready += got
        if len(ready) >= want:
            break
        if alive(ray):
            silent_since = time.monotonic()
        elif time.monotonic() - silent_since > LOST_AFTER_S:
            raise RayLost(f"lost the Ray cluster ({where}): no answer for {LOST_AFTER_S:.0f} s")
    return ready, pending


def remote_error(ray, err) -> RayError:
    """One line for an error raised on Ray: the remote exception's type and message, or an
    actor that kept dying."""
    if isinstance(err, ray.exceptions.RayTaskError):
        cause = err.cause if getattr(err, "cause", None) is not None else err
        text = str(cause).strip().splitlines()
        return RayError(f"a Ray worker raised {type(cause).__name__}: "
                        f"{text[-1] if text else ''}")
    text = str(err).strip().splitlines()
    return RayError(f"a Ray actor failed {RETRIES + 1} times ({type(err).__name__}: "
                    f"{text[0] if text else ''})")


def canary(episode) -> np.ndarray:
    """A fixed genome for the build check (weights N(0, 0.5^2), phases U[0, 2 pi); a body that
    evolves: its genes 0, the body in the middle of every bound)."""
    layout = episode.layout
    rng = np.random.default_rng(0xCA9A)
    g = rng.normal(0.0, 0.5, layout.size)
    g[layout.size - layout.n_act:] = rng.uniform(0.0, 2 * np.pi, layout.n_act)
    return np.concatenate([np.zeros(episode.body_genes), g])[None]


def local_evaluator(episode, threads: int):
    """This process's evaluator of ``episode``: a batch (Evaluator), or per-body worlds
    (BodyEvaluator) for a body that evolves."""
    if episode.morphology.evolve:
        from aquaevo.evaluate.bodies import BodyEvaluator

        return BodyEvaluator(episode, threads=threads)
    from aquaevo.evaluate.local import Evaluator

    return Evaluator(episode, threads=threads)


class _Worker:
    """A Ray actor: one compiled world and its batch (``Evaluator``), on ``threads`` threads, built
    at its first call (so that the build check comes first)."""

    def __init__(self, episode, threads: int) -> None:
        self.episode, self.threads, self.evaluator = episode, threads, None

    def fingerprint(self) -> str:
        return build_fingerprint()

    def pid(self) -> int:
        return os.getpid()

    def simulate(self, genomes: np.ndarray, lights: np.ndarray | None):
        if self.evaluator is None:
            from aquaevo._native import load_plugins

            load_plugins()  # in this worker process (idempotent)

            self.evaluator = local_evaluator(self.episode, self.threads)
        return self.evaluator._simulate(genomes, lights)


class RayPool:
    """Evaluation on Ray actors; see the module docstring."""

    def __init__(self, episode, *, address: str | None = None, actors: int | None = None,
                 threads: int = 1) -> None:
        self.ray, self.where, self._stop = start_ray(address)
        self.actors, self.pg, self.threads = [], None, threads
        try:
            self._start(episode, actors, threads)
        except RayLost:
            raise
        except BaseException:
            self.close()
            raise

    def _start(self, episode, actors, threads) -> None:
        ray = self.ray
        from ray.util.placement_group import placement_group, remove_placement_group
        from ray.util.scheduling_strategies import PlacementGroupSchedulingStrategy

        free = int(ray.available_resources().get("CPU", 0))
        cpus = int(ray.cluster_resources().get("CPU", 0))
        n = actors if actors is not None else max(1, free // threads)
        refusal = (f"{n} Ray actors of {threads} threads need {n * threads} CPUs, {threads} on "
                   f"one node each, but {self.where} has {free} free (of {cpus}): ask for fewer "
                   f"actors (--ray-actors) or threads (--threads)")
        if n * threads > free:
            raise RayError(refusal)
        self.pg = placement_group([{"CPU": threads}] * n, strategy="PACK")
        done, waited = _in_thread(lambda: ray.wait([self.pg.ready()], timeout=PLACE_S),
                                  PLACE_S + 5)
        if not done:
            raise RayLost(f"lost the Ray cluster ({self.where}) while reserving CPUs")
        if not waited[0]:
            remove_placement_group(self.pg)
            self.pg = None
            raise RayError(refusal)
        worker = ray.remote(_Worker)
        self.actors = [worker.options(
            num_cpus=threads, max_restarts=RETRIES, max_task_retries=RETRIES,
            scheduling_strategy=PlacementGroupSchedulingStrategy(self.pg, i)).remote(
                episode, threads) for i in range(n)]
        mine = build_fingerprint()
        for fp in self._get([a.fingerprint.remote() for a in self.actors]):
            if fp != mine:
                raise RayError(f"a Ray actor runs another build of aquaevo ({fp}) than this "
                               f"process ({mine}); install the same aquaevo and mujoco on "
                               f"every node")
        genome = canary(episode)
        here = local_evaluator(episode, 1)._simulate(genome)[0]
        for fitness, _ in self._get([a.simulate.remote(genome, None) for a in self.actors]):
            if fitness.tobytes() != here.tobytes():
                raise RayError(f"a Ray actor computes other bits than this process for the "
                               f"same episode ({fitness[0]!r} against {here[0]!r}): another "
                               f"build or platform; install the same aquaevo, mujoco and numpy "
                               f"on every node")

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

    def _get(self, refs: list):
        ray = self.ray
        wait_all(ray, refs, self.where)
        try:
            return ray.get(refs)
        except ray.exceptions.RayError as err:
            if not isinstance(err, ray.exceptions.RayTaskError) and not alive(ray):
                raise RayLost(f"lost the Ray cluster ({self.where}): "
                              f"{type(err).__name__}") from None
            raise remote_error(ray, err) from None

    def close(self) -> None:
        """Stop the actors, release their CPUs, stop the Ray this pool started (at most 30 s:
        a cluster in trouble must not hang the end of a run)."""
        actors, pg, stop = self.actors, self.pg, self._stop
        self.actors, self.pg, self._stop = [], None, lambda: None

        def release():
            for a in actors:
                self.ray.kill(a)
            if pg is not None:
                from ray.util.placement_group import remove_placement_group

                remove_placement_group(pg)
            stop()

        try:
            _in_thread(release, 30.0)
        except Exception:  # noqa: S110  (releasing what is gone: nothing to do)
            pass
