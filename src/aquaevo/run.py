"""A run of the paper's experiment in a run directory, crash-safe and resumable.

The run directory (these names are a contract):
- ``config.toml``: the fully resolved settings, and the versions that made the run;
- ``history.csv``: ``generation,best,mean,worst,diverged,elapsed_s,evaluations``, one row per
  generation, flushed as it goes (best, mean and worst of the generation's finite fitnesses;
  diverged counted; ``evaluations``: episodes simulated since the start, an integer: a genome
  whose fitness is reused is not simulated, with K lights a genome is K episodes, and reference
  episodes (the motionless genome's of multi-light fitness) count);
- ``elite.npz``: the best genome so far (``genome``, ``fitness``, ``generation``);
- ``checkpoint.npz``: everything needed to continue, written atomically every generation (write,
  then rename), with the one before kept as ``checkpoint.prev.npz``. Format 2 (NumPy's .npz):
  ``meta``, a JSON string: ``{"format": 2, "optimizer": kind, "state": {...}, "elapsed": s,
  "lights": {...} or absent, "cache_lights": ...}``, where ``state`` is the optimizer's
  ``state_dict()`` without its arrays; each array ``X`` of that state is the npz entry
  ``opt.X`` (the GA: ``opt.population``, ``opt.best_genome``; CMA-ES and nevergrad:
  ``opt.pickle``, the library's object pickled, protocol 5, readable by the pinned version);
  ``history`` (G, 7), the rows of history.csv; ``cache.genomes``, ``cache.fitness``: the last
  generation's genomes and fitness (a resumed run reuses, and counts, what an undisturbed one
  would). One file, so the optimizer's state and the history can never disagree. Format 1 (runs
  before the ``evaluations`` column) cannot be resumed: its evaluations are unknown;
- ``run.log``: what happened, when.

After a SIGKILL at any moment the run resumes from the newest intact checkpoint: the history is
rewritten from it and the lost generation recomputed, identically (evaluation is deterministic).
"""

from __future__ import annotations

import math
import os
import platform
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import tomli_w

from aquaevo import __version__
from aquaevo.checkpoint import (  # noqa: F401  (re-exported: the run's files in one place)
    CHECKPOINT_BYTES,
    FORMAT,
    Checkpoint,
    OldCheckpoint,
    RunError,
    checkpoint_every,
    library_versions,
    load_checkpoint,
    save_checkpoint,
)
from aquaevo.creature.mjcf import MESH_FOLDER
from aquaevo.evaluate import Evaluator
from aquaevo.optim.cmaes import CMAES
from aquaevo.optim.ga import GA
from aquaevo.settings import Settings, load_settings, settings_to_dict
from aquaevo.task.lights import TrainingLights
from aquaevo.validate_creature import convergence_warning, timestep_convergence

CONFIG, HISTORY, ELITE, CHECKPOINT, PREVIOUS, LOG = (
    "config.toml", "history.csv", "elite.npz", "checkpoint.npz", "checkpoint.prev.npz", "run.log")
CREATURE_FILE = "creature.xml"  # an MJCF creature's copy (its meshes in MESH_FOLDER)
RUN_FILES = (CONFIG, HISTORY, ELITE, CHECKPOINT, PREVIOUS, LOG)
HEADER = "generation,best,mean,worst,diverged,elapsed_s,evaluations"
COLUMNS = len(HEADER.split(","))



def experiment_sampler(n_act: int, sigma: float):
    """The initial distribution: every weight N(0, sigma^2), the phases (last n_act genes)
    U[0, 2 pi)."""

    def sample(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
        x = rng.normal(0.0, sigma, (count, n))
        x[:, n - n_act:] = rng.uniform(0.0, 2 * np.pi, (count, n_act))
        return x

    return sample


def make_ga(settings: Settings) -> GA:
    layout = settings.episode.layout
    return GA(layout.size, settings.ga, seed=settings.run.seed,
              sampler=experiment_sampler(layout.n_act, settings.ga.init_sigma))


def make_optimizer(settings: Settings):
    """The run's optimizer (``[optimizer] kind``) over its genome, seeded by ``run.seed``."""
    kind, layout = settings.optimizer.kind, settings.episode.layout
    if kind == "ga":
        return make_ga(settings)
    if kind in ("cmaes", "sep-cmaes"):
        return CMAES(layout.size, settings.cmaes, separable=kind == "sep-cmaes",
                     seed=settings.run.seed,
                     sampler=experiment_sampler(layout.n_act, settings.cmaes.init_sigma))
    from aquaevo.optim.ng import Nevergrad

    return Nevergrad(layout.size, settings.nevergrad, seed=settings.run.seed,
                     budget=settings.run.generations * settings.nevergrad.population)


def optimizer_label(settings: Settings) -> str:
    """The optimizer in words, e.g. ``ga``, ``sep-cmaes``, ``nevergrad DE``."""
    kind = settings.optimizer.kind
    return f"nevergrad {settings.nevergrad.optimizer}" if kind == "nevergrad" else kind


def versions() -> dict:
    return {"aquaevo": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            **{k: v for k, v in library_versions().items() if v},
            "python": platform.python_version(), "platform": platform.platform()}


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        write(f)
    os.replace(tmp, path)


def _format(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else "inf"


def history_row(generation: int, fitness: np.ndarray, elapsed: float, evaluations: int
                ) -> np.ndarray:
    finite = fitness[np.isfinite(fitness)]
    if len(finite):
        best, mean, worst = finite.min(), finite.mean(), finite.max()
    else:
        best = mean = worst = math.inf
    return np.array([generation, best, mean, worst, len(fitness) - len(finite), elapsed,
                     evaluations])


def _csv_line(row: np.ndarray) -> str:
    g, best, mean, worst, diverged, elapsed, evaluations = row
    return (f"{int(g)},{_format(best)},{_format(mean)},{_format(worst)},{int(diverged)},"
            f"{elapsed:.3f},{int(evaluations)}\n")


class ClusterLost(RunError):
    """The Ray cluster went away mid-run (the checkpoint is intact: --resume continues)."""


@dataclass(frozen=True)
class Backend:
    """Where a population is simulated; not a run setting (it changes no result): ``local``
    (this process's batch) or ``ray`` (actors on a Ray cluster: aquaevo.distributed)."""

    kind: str = "local"
    address: str | None = None  # a Ray cluster's HOST:PORT or auto; None: RAY_ADDRESS, else own
    actors: int | None = None  # None: the cluster's CPUs over the threads per actor, at least 1

    def __post_init__(self) -> None:
        if self.kind not in ("local", "ray"):
            raise ValueError(f"backend must be local or ray, got {self.kind!r}")
        if self.kind == "local" and (self.address is not None or self.actors is not None):
            raise ValueError("--ray-address and --ray-actors need --backend ray")


def make_evaluator(settings: Settings, threads: int | None, backend: Backend | None):
    """The run's Evaluator on its backend, and a function that releases the backend."""
    if backend is None or backend.kind == "local":
        return Evaluator(settings.episode, threads=threads), lambda: None
    from aquaevo.distributed import RayError, RayLost, RayPool

    try:
        pool = RayPool(settings.episode, address=backend.address, actors=backend.actors,
                       threads=threads or 1)
    except RayLost as err:
        raise ClusterLost(str(err)) from None
    except RayError as err:
        raise RunError(str(err)) from None
    evaluator = Evaluator(settings.episode, threads=pool.threads, pool=pool)
    return evaluator, pool.close


class RunLog:
    def __init__(self, path: Path) -> None:
        self.path = path

    def __call__(self, message: str) -> None:
        with open(self.path, "a") as f:
            f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {message}\n")


def _write_elite(run_dir: Path, genome: np.ndarray, fitness: float, generation: int) -> None:
    _atomic_write(run_dir / ELITE, lambda f: np.savez(
        f, genome=genome, fitness=np.float64(fitness), generation=np.int64(generation)))


def _write_history(run_dir: Path, rows: np.ndarray) -> None:
    with open(run_dir / HISTORY, "w") as f:
        f.write(HEADER + "\n")
        f.writelines(_csv_line(r) for r in rows)


def read_history(run_dir: Path) -> np.ndarray:
    """history.csv as a (G, 7) array (a run from before the ``evaluations`` column: NaN there)."""
    with open(run_dir / HISTORY) as f:
        columns = len(f.readline().strip().split(","))
    rows = np.loadtxt(run_dir / HISTORY, delimiter=",", skiprows=1, ndmin=2).reshape(-1, columns)
    if columns < COLUMNS:
        rows = np.hstack([rows, np.full((len(rows), COLUMNS - columns), np.nan)])
    return rows


# keys added after runs were already made, with the value that reproduces those runs: a run's
# config.toml holds every key of its time, so a key it lacks takes the behaviour before the key
LEGACY_VALUES = {("brain", "limit_brake"): 0.0}


def saved_settings(run_dir: Path) -> Settings:
    if not (run_dir / CONFIG).exists():
        raise RunError(f"{run_dir} holds no run ({CONFIG} is missing)")
    try:
        return load_settings(run_dir / CONFIG, legacy=LEGACY_VALUES)
    except ValueError as err:
        raise RunError(f"{run_dir / CONFIG} is not a valid run config: {err}") from None


def settings_difference(a: Settings, b: Settings) -> list[str]:
    da, db = settings_to_dict(a), settings_to_dict(b)
    out = []
    for section in da:
        for key in sorted(set(da[section]) | set(db[section])):
            if da[section].get(key) != db[section].get(key):
                out.append(f"{section}.{key}: run has {da[section].get(key)!r}, "
                           f"asked {db[section].get(key)!r}")
    return out


def prepare_new(run_dir: Path, settings: Settings, *, force: bool) -> Settings:
    """Create (or, with ``force``, empty) the run directory and write its config; the
    settings of the run (an MJCF creature: its copy in the run directory)."""
    if run_dir.exists() and not run_dir.is_dir():
        raise RunError(f"--out {run_dir} exists and is not a directory")
    existing = [n for n in RUN_FILES if (run_dir / n).exists()]
    if existing and not force:
        raise RunError(f"{run_dir} already holds a run ({', '.join(existing)}); resume it with "
                       f"--resume {run_dir}, or start over with --force")
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in (*RUN_FILES, CHECKPOINT + ".tmp", ELITE + ".tmp", CREATURE_FILE):
        (run_dir / name).unlink(missing_ok=True)
    shutil.rmtree(run_dir / MESH_FOLDER, ignore_errors=True)
    doc = settings_to_dict(settings)
    if settings.creature.kind == "mjcf":  # the run keeps its own copy, relative to itself
        settings.creature.copy_into(run_dir)
        doc["creature"]["path"] = CREATURE_FILE
    doc["versions"] = versions()
    (run_dir / CONFIG).write_text(
        "# aquaevo run: fully resolved settings (edit nothing: --resume checks them)\n"
        + tomli_w.dumps(doc))
    return saved_settings(run_dir)


def newest_checkpoint(run_dir: Path, log: RunLog, kind: str) -> Checkpoint | None:
    """The newest intact checkpoint, or None for a run that never finished a generation."""
    errors = []
    for name in (CHECKPOINT, PREVIOUS):
        path = run_dir / name
        if not path.exists():
            continue
        try:
            ck = load_checkpoint(path)
        except RunError as err:
            if isinstance(err, OldCheckpoint):
                raise
            errors.append(str(err))
            log(f"warning: {err}")
            continue
        if ck.kind != kind:
            raise RunError(f"{path} holds the state of optimizer {ck.kind!r}, but the run's "
                           f"config says {kind!r}")
        if name == PREVIOUS:
            log(f"resuming from {PREVIOUS} (generation {ck.done}): {CHECKPOINT} was "
                f"{'corrupted' if errors else 'missing'}")
        return ck
    if errors:
        raise RunError("; ".join(errors) + f". Nothing can be resumed; the generations already "
                       f"done are in {run_dir / HISTORY}")
    return None


class Progress:
    """A tqdm bar on a terminal; plain lines otherwise."""

    def __init__(self, total: int, done: int, enabled: bool, label: str = "evolve") -> None:
        self.total, self.enabled, self.label = total, enabled, label
        self.bar = None
        self.start, self.start_done = time.perf_counter(), done
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, unit="gen", dynamic_ncols=True,
                            desc=label)

    def update(self, row: np.ndarray, best: float) -> None:
        """After generation row[0]; ``best`` is the best so far (the row's is the generation's)."""
        g, mean, evaluations = int(row[0]), row[2], int(row[6])
        if self.bar is not None:
            self.bar.set_postfix_str(f"evals {evaluations} best {best:.1f} mean {mean:.1f}",
                                     refresh=False)
            self.bar.update(1)
        elif self.enabled:
            done = g + 1 - self.start_done
            elapsed = time.perf_counter() - self.start
            remaining = elapsed / done * (self.total - g - 1)
            print(f"{self.label}: generation {g + 1}/{self.total}  evaluations {evaluations}  "
                  f"best {best:.2f}  mean {mean:.2f}  elapsed {elapsed:.1f} s  "
                  f"remaining {remaining:.0f} s", flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def evolve(settings: Settings | None, run_dir: str | Path, *, threads: int | None = None,
           resume: bool = False, force: bool = False, progress: bool = True,
           warn=None, backend: Backend | None = None) -> dict:
    """Run (or resume) the experiment in ``run_dir``; returns a summary. With ``resume``,
    ``settings`` may be None (the run's own) or must equal the run's. ``backend`` (default
    local) and ``threads`` (on Ray: per actor, default 1) change no result. The creature's warnings
    (``creature_warnings``) go to run.log and, before the first generation, to ``warn``."""
    run_dir = Path(run_dir)
    if resume:
        saved = saved_settings(run_dir)
        if settings is not None and settings != saved:
            diff = settings_difference(saved, settings)
            raise RunError(f"{run_dir} was run with other settings; refusing to resume with "
                           f"these: " + "; ".join(diff))
        settings = saved
    else:
        settings = prepare_new(run_dir, settings or Settings(), force=force)
    log = RunLog(run_dir / LOG)
    for line in creature_warnings(settings):
        log(line)
        if warn is not None:
            warn(line)
    opt = make_optimizer(settings)
    lights = (TrainingLights(settings.task, settings.run.seed) if settings.task.multi_light
              else None)
    evaluator, release = make_evaluator(settings, threads, backend)
    try:
        summary = _generations(settings, run_dir, log, opt, lights, evaluator, resume, threads,
                               progress)
    except ClusterLost:
        raise  # the cluster is gone: releasing it could hang
    except BaseException:
        release()
        raise
    release()
    return summary


def _generations(settings, run_dir, log, opt, lights, evaluator, resume, threads, progress):
    generations = settings.run.generations
    kind, label = settings.optimizer.kind, optimizer_label(settings)
    history = np.zeros((0, COLUMNS))
    elapsed, evaluations = 0.0, 0
    if resume:
        ck = newest_checkpoint(run_dir, log, kind)
        if ck is not None:
            try:
                opt.load_state_dict(ck.state)
            except Exception as err:  # a pickle of other code, or a garbled state
                raise RunError(f"cannot restore the optimizer's state from the checkpoint of "
                               f"{run_dir} ({type(err).__name__}: {err})") from None
            history, elapsed, evaluations = ck.history, ck.elapsed, ck.evaluations
            if lights is not None and ck.lights is not None:
                lights.load_state_dict(ck.lights)
            if ck.cache is not None:
                evaluator.load_cache_state(ck.cache)
        if len(history) >= generations:
            return {"finished": True, "already": True, "generations": len(history),
                    "best": opt.best_fitness, "evaluations": evaluations,
                    "run_dir": str(run_dir)}
        log(f"resume at generation {len(history)} of {generations}")
    else:
        log(f"start: {generations} generations, optimizer {label}, population "
            f"{settings.population or 'the library default'}, seed {settings.run.seed}")
    _write_history(run_dir, history)  # drops rows past the checkpoint
    where = ("local" if evaluator.pool is None else
             f"ray: {len(evaluator.pool.actors)} actors on {evaluator.pool.where}")
    log(f"backend {where}; threads {evaluator.threads}; genome of {evaluator.genome_size} "
        f"genes; {evaluator.nstep} physics steps an episode")
    bar = Progress(generations, len(history), progress, label)
    state_bytes = 0
    eval_time = total_time = 0.0
    try:
        with open(run_dir / HISTORY, "a") as hist:
            for g in range(len(history), generations):
                t0 = time.perf_counter()
                population = opt.ask()
                t1 = time.perf_counter()
                try:
                    if lights is None:
                        result = evaluator.evaluate(population)
                    else:
                        result = evaluator.evaluate_multi(
                            population, lights.for_generation(),
                            reuse=not settings.task.resample_lights)
                except Exception as err:
                    if evaluator.pool is None:
                        raise
                    from aquaevo.distributed import RayError, RayLost

                    if not isinstance(err, RayError):
                        raise
                    log(f"generation {g}: {err}")
                    message = (f"{err}; the {len(history)} generations done are kept: continue "
                               f"with aquaevo evolve --resume {run_dir} (locally, or on Ray)")
                    if isinstance(err, RayLost):
                        raise ClusterLost(message) from None
                    raise RunError(message) from None
                t2 = time.perf_counter()
                before = opt.best_fitness
                opt.tell(result.fitness)
                evaluations += result.episodes
                row = history_row(g, result.fitness, elapsed + (t2 - t0), evaluations)
                hist.write(_csv_line(row))
                hist.flush()
                if opt.best_fitness < before:
                    _write_elite(run_dir, opt.best_genome, opt.best_fitness, opt.best_generation)
                history = np.vstack([history, row])
                elapsed = row[5]
                if (g + 1) % checkpoint_every(state_bytes) == 0 or g + 1 == generations:
                    state = opt.state_dict()
                    state_bytes = sum(v.nbytes for v in state.values()
                                      if isinstance(v, np.ndarray))
                    save_checkpoint(run_dir, Checkpoint(
                        kind, state, history, elapsed,
                        None if lights is None else lights.state_dict(),
                        evaluator.cache_state()))
                t3 = time.perf_counter()
                eval_time += t2 - t1
                total_time += t3 - t0
                if result.diverged.any():
                    log(f"generation {g}: {int(result.diverged.sum())} diverged (scored inf)")
                bar.update(row, opt.best_fitness)
    except KeyboardInterrupt:
        bar.close()
        log(f"interrupted after generation {len(history) - 1}")
        raise
    bar.close()
    overhead = 1 - eval_time / total_time if total_time else 0.0
    log(f"finished: best {opt.best_fitness!r} (generation {opt.best_generation}); bookkeeping and "
        f"I/O {100 * overhead:.2f} % of generation time")
    convergence, warning = None, ("warning: every individual diverged (scored inf): there is no "
                                  "elite to check for timestep convergence")
    if opt.best_genome is not None:
        convergence = timestep_convergence(opt.best_genome, settings.episode, threads=threads)
        log(f"elite at dt/2: {convergence['fitness_half_dt']!r}, at dt/4: "
            f"{convergence['fitness_quarter_dt']!r} (changes "
            f"{convergence['change_half_dt']:.4%}, {convergence['change_quarter_dt']:.4%}): "
            + ("converged" if convergence["passed"] else "NOT converged"))
        warning = convergence_warning(convergence)
    if warning:
        log(warning)
    return {"finished": True, "already": False, "generations": len(history),
            "evaluations": evaluations, "best": opt.best_fitness,
            "best_generation": opt.best_generation,
            "bookkeeping_fraction": overhead, "seconds": total_time, "run_dir": str(run_dir),
            "convergence": convergence, "warning": warning}


def creature_warnings(settings: Settings) -> list[str]:
    """``warning:`` lines about the creature: not neutrally buoyant; servos too stiff for the
    timestep (their fastest coupled mode beyond the explicit integrator's stability)."""
    from aquaevo.creature.base import servo_stability
    from aquaevo.task.world import build_world

    out = []
    line = settings.creature.density_warning(settings.water.density)
    if line:
        out.append(line)
    line = servo_stability(build_world(settings.episode, brain=False).model)
    if line:
        out.append(line)
    return out


def load_genome(path: Path, size: int) -> tuple[np.ndarray, dict]:
    """A genome from an ``elite.npz`` (or any .npz with ``genome``) or a .npy file, checked."""
    try:
        if path.suffix == ".npy":
            genome, info = np.load(path, allow_pickle=False), {}
        else:
            with np.load(path, allow_pickle=False) as z:
                genome = z["genome"]
                info = {k: z[k].item() for k in ("fitness", "generation") if k in z}
    except FileNotFoundError:
        raise RunError(f"no genome file {path}") from None
    except Exception as err:
        raise RunError(f"cannot read a genome from {path} ({type(err).__name__}: {err})") from None
    genome = np.asarray(genome, dtype=np.float64)
    if genome.shape != (size,):
        raise RunError(f"{path} holds a genome of shape {genome.shape}; this run's genomes have "
                       f"{size} genes")
    if not np.all(np.isfinite(genome)):
        raise RunError(f"{path} holds a genome with NaN or infinite genes")
    return genome, info


def load_elite(run_dir: Path, size: int) -> tuple[np.ndarray, dict]:
    if not (run_dir / ELITE).exists():
        raise RunError(f"{run_dir} has no {ELITE} yet (no generation has finished)")
    return load_genome(run_dir / ELITE, size)
