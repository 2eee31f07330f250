"""aquaevo's Python API: evolve a run, load one, and work with its elite.

>>> import aquaevo
>>> run = aquaevo.evolve(out="runs/first", generations=3)   # what `aquaevo evolve` makes
>>> run.history["best"]                                        # lower is better
>>> run.evaluate() == run.elite_fitness                        # simulated anew: True
>>> run.analyze()["min_distance_m"], run.replay().page

Every function here is what a command of the CLI does (``aquaevo evolve``, ``analyze``,
``replay``, ``report``), with the same checks and the same one-line errors (``RunError`` or
``ValueError``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aquaevo.experiment.errors import RunError
from aquaevo.experiment.rundir import (
    HEADER,
    load_cell,
    load_elite,
    load_genome,
    read_history,
    saved_settings,
)
from aquaevo.experiment.settings import Settings, load_settings, with_overrides

__all__ = ["Replay", "Run", "evolve", "load_run"]


@dataclass(frozen=True)
class Replay:
    """What ``Run.replay`` wrote and measured."""

    page: Path  # replay.html
    fitness: float  # the replayed episode's fitness (+inf if it diverged)
    diverged: bool
    recorded: float | None  # the fitness recorded for the genome, where it is known
    identical: bool | None  # the run's task simulated anew gives ``recorded`` to the bit
    video: Path | None = None  # elite.mp4, when asked for
    frames: int = 0


class Run:
    """A run directory (``aquaevo evolve``'s): its settings, history and elite.

    ``Run(path)`` reads ``config.toml`` (one ``RunError`` naming what is wrong when it is not a
    run); the history and the elite are read when asked for, so that a run in progress shows
    its latest state.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.settings: Settings = saved_settings(self.path)

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r})"

    @property
    def history(self) -> dict[str, np.ndarray]:
        """history.csv by column name (``generation``, ``best``, ``mean``, ``worst``,
        ``diverged``, ``elapsed_s``, ``evaluations``), one array of G rows each; fitness is
        lower-is-better."""
        rows = read_history(self.path)
        return {name: rows[:, k] for k, name in enumerate(HEADER.split(","))}

    @property
    def elite(self) -> np.ndarray:
        """(n,) float64: elite.npz's genome (the body's genes first where the body evolves)."""
        return self.genome()[0]

    @property
    def elite_fitness(self) -> float:
        """The fitness recorded for the elite (elite.npz's ``fitness``)."""
        return float(self.genome()[1]["fitness"])

    @property
    def elite_generation(self) -> int:
        """The generation whose evaluation recorded the elite's fitness (0-based)."""
        return int(self.genome()[1]["generation"])

    def genome(self, cell: tuple[int, int] | None = None) -> tuple[np.ndarray, dict]:
        """(genome, its info: ``fitness`` and ``generation`` or ``cell``): the elite, or with
        ``cell`` that map-elites cell's elite (archive.csv)."""
        size = self.settings.episode.genome_size
        return load_cell(self.path, cell, size) if cell is not None else load_elite(self.path,
                                                                                     size)

    def evaluate(self, genome: np.ndarray | None = None, *, generation: int | None = None,
                 threads: int | None = None) -> float:
        """The fitness of the elite (or ``genome``) simulated anew on the run's own task: one
        episode of ``task.light``, or for a multi-light run the K lights of the elite's
        generation (``generation`` for another genome), drawn again from the run's light
        stream, each divided by a motionless body's fitness there. For the elite it equals
        ``elite_fitness`` to the bit."""
        from aquaevo.experiment.elite import elite_fitness

        if genome is None:
            genome, info = self.genome()
            generation = info.get("generation") if generation is None else generation
        else:
            genome = np.asarray(genome, dtype=np.float64)
        return elite_fitness(self.settings, genome, generation, threads=threads)

    def analyze(self, *, light: tuple[float, float, float] | None = None,
                cell: tuple[int, int] | None = None) -> dict:
        """What ``aquaevo analyze --json`` prints: the elite's episode measured (with the run's
        light, or ``light`` in m); ``cell``: a map-elites cell's elite."""
        from aquaevo.measure.analysis import analyze

        genome, _ = self.genome(cell)
        episode, body_genome = self.settings.episode.body_of(genome)
        result = analyze(body_genome, _with_light(episode, light))
        if self.settings.episode.morphology.evolve:  # the elite's own body, decoded
            from aquaevo.creature import creature_to_dict
            from aquaevo.creature.morphology import descriptor_values

            result["body"] = creature_to_dict(episode.creature)
            result["body"]["descriptors"] = descriptor_values(episode.creature)
            if cell is not None:
                result["cell"] = list(cell)
        return result

    def replay(self, out: str | Path | None = None, *, genome: str | Path | None = None,
               light: tuple[float, float, float] | None = None,
               cell: tuple[int, int] | None = None, video: bool = False,
               progress: bool = False) -> Replay:
        """Re-simulate the elite (or the genome file ``genome``, or ``cell``'s elite) and write
        ``replay.html`` (and with ``video`` ``elite.mp4``) into ``out`` (default: the run
        directory), atomically. The recorded fitness is compared with the run's task simulated
        anew (``evaluate``), unless the light is moved."""
        from aquaevo.evaluate import record
        from aquaevo.task.world import build_world
        from aquaevo.tools.replay import replay_data, write_replay_html, write_video

        if genome is not None and cell is not None:
            raise ValueError("genome and cell are exclusive: replay a file's genome or an "
                             "archive cell's elite")
        if genome is not None:
            whole, info = load_genome(Path(genome), self.settings.episode.genome_size)
        else:
            whole, info = self.genome(cell)
        episode, body_genome = self.settings.episode.body_of(whole)
        episode = _with_light(episode, light)
        out = self._out(out)
        world = build_world(episode)
        rec = record(body_genome, world=world, water_forces=True, progress=progress)
        recorded = info.get("fitness") if light is None else None
        identical = None
        if recorded is not None:
            if self.settings.task.multi_light and "generation" not in info:
                recorded = None  # (an archive cell's lights are not recorded)
            else:
                fitness = (rec.fitness if not self.settings.task.multi_light else
                           self.evaluate(whole, generation=info["generation"]))
                identical = fitness == recorded
        title = (f"{self.path.name}: " + (Path(genome).name if genome is not None else
                 f"elite of cell {cell[0]},{cell[1]}" if cell is not None else
                 f"elite of generation {info.get('generation', '?')}"))
        if light is not None:
            title += f", light moved to {tuple(light)}"
        page = write_replay_html(out / "replay.html", replay_data(rec, world, title=title))
        frames, path = 0, None
        if video:
            path = out / "elite.mp4"
            frames = write_video(path, world, body_genome)
        return Replay(page, rec.fitness, rec.diverged, recorded, identical, path, frames)

    def report(self, out: str | Path | None = None, *, cell: tuple[int, int] | None = None,
               progress: bool = False) -> Path:
        """Write ``report.html`` and its figures into ``out`` (default: the run directory), and
        ``replay.html`` there when it is missing; returns the page's path."""
        from aquaevo.evaluate import record
        from aquaevo.experiment.settings import optimizer_label
        from aquaevo.task.world import build_world
        from aquaevo.tools.replay import replay_data, write_replay_html
        from aquaevo.tools.report import write_report

        out = self._out(out)
        genome, info = self.genome(cell)
        episode, body_genome = self.settings.episode.body_of(genome)
        world = build_world(episode)
        page = out / "replay.html"
        rec = record(body_genome, world=world, water_forces=not page.exists(), progress=progress)
        if not page.exists():
            write_replay_html(page, replay_data(
                rec, world, title=f"{self.path.name}: elite of generation "
                                  f"{info.get('generation')}"))
        s = self.settings
        return write_report(self.path, world, rec, body_genome, info, run_seed=s.run.seed,
                            optimizer=optimizer_label(s), out=out,
                            map_elites=s.map_elites if s.optimizer.kind == "map-elites" else None)

    def _out(self, out: str | Path | None) -> Path:
        path = self.path if out is None else Path(out)
        if path.exists() and not path.is_dir():
            raise RunError(f"--out {path} exists and is not a directory")
        path.mkdir(parents=True, exist_ok=True)
        return path


def _with_light(episode, light):
    """``episode`` with its light moved to ``light`` (x, y, z in m; None: as it is), checked as
    ``task.light`` is."""
    if light is None:
        return episode
    from dataclasses import replace

    return replace(episode, task=replace(episode.task, light=light))


def load_run(path: str | Path) -> Run:
    """The run in directory ``path`` (finished or in progress); a ``RunError`` when there is
    none."""
    return Run(path)


def evolve(config: str | Path | Settings | None = None, *, out: str | Path,
           threads: int | None = None, progress: bool = False, force: bool = False,
           backend: str = "local", ray_address: str | None = None,
           ray_actors: int | None = None, **overrides) -> Run:
    """Run the experiment into the run directory ``out`` (what ``aquaevo evolve`` makes) and
    return it.

    ``config``: a TOML file's path, a ``Settings``, or None (the paper's settings).
    ``overrides``: the run flags of ``aquaevo evolve``, checked as the CLI checks them:
    ``seed``, ``generations``, ``population``, ``steps`` (whole numbers), ``optimizer`` (ga,
    cmaes, sep-cmaes, nevergrad, map-elites), ``creature`` (a built-in's name or an MJCF file).
    ``threads`` and ``backend`` (``local`` or ``ray``) change no result. ``force`` starts over in
    an ``out`` that holds a run; otherwise such an ``out`` is refused (continue it with
    ``aquaevo evolve --resume``)."""
    from aquaevo.evaluate.backend import Backend
    from aquaevo.experiment.run import evolve as run_evolve

    if isinstance(config, Settings):
        base = config
    elif config is None:
        base = Settings()
    elif isinstance(config, str | Path):
        base = load_settings(config)
    else:
        raise ValueError(f"config must be a TOML file's path, a Settings or None, got "
                         f"{type(config).__name__}")
    settings = with_overrides(base, **overrides)
    run_evolve(settings, Path(out), threads=threads, force=force, progress=progress,
               backend=Backend(backend, ray_address, ray_actors))
    return Run(out)
