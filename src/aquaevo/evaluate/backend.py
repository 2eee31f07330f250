"""Where a population is simulated, chosen in one place: this process's batch (``local``) or
actors on a Ray cluster (``ray``). The backend changes no result."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from aquaevo.evaluate.local import Evaluator
from aquaevo.task.world import EpisodeSettings

BACKENDS = ("local", "ray")  # this process's batch; actors on a Ray cluster


@dataclass(frozen=True)
class Backend:
    """Where a population is simulated; not a run setting (it changes no result): ``local``
    (this process's batch) or ``ray`` (actors on a Ray cluster: aquaevo.evaluate.ray)."""

    kind: str = "local"
    address: str | None = None  # a Ray cluster's HOST:PORT or auto; None: RAY_ADDRESS, else own
    actors: int | None = None  # None: the cluster's CPUs over the threads per actor, at least 1

    def __post_init__(self) -> None:
        if self.kind not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got "
                             f"{self.kind!r}")
        if self.kind == "local" and (self.address is not None or self.actors is not None):
            raise ValueError("--ray-address and --ray-actors need --backend ray")


def make_evaluator(episode: EpisodeSettings, threads: int | None, backend: Backend | None
                   ) -> tuple[Evaluator, Callable[[], None]]:
    """The Evaluator of ``episode`` on ``backend`` (None: local), and a function that releases
    the backend. Raises ``aquaevo.evaluate.ray.RayError`` (``RayLost`` for a lost cluster) when
    Ray cannot serve."""
    from aquaevo.evaluate.bodies import BodyEvaluator

    kind = BodyEvaluator if episode.morphology.evolve else Evaluator
    if backend is None or backend.kind == "local":
        return kind(episode, threads=threads), lambda: None
    from aquaevo.evaluate.ray import RayPool

    pool = RayPool(episode, address=backend.address, actors=backend.actors, threads=threads or 1)
    return kind(episode, threads=pool.threads, pool=pool), pool.close
