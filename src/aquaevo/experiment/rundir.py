"""The files of a run directory: their names, the history, the config, the elite; reading them
back with one clear error.

The run directory (these names are a contract):
- ``config.toml``: the fully resolved settings, and the versions that made the run;
- ``history.csv``: ``generation,best,mean,worst,diverged,elapsed_s,evaluations``, one row per
  generation, flushed as it goes (best, mean and worst of the generation's finite fitnesses;
  diverged counted; ``evaluations``: episodes simulated since the start, an integer: a genome
  whose fitness is reused is not simulated, with K lights a genome is K episodes, and reference
  episodes (the motionless genome's of multi-light fitness) count);
- ``elite.npz``: the best genome so far (``genome``, ``fitness``, ``generation``); after the
  end-of-run check, the best genome that passes it when the best does not (``convergence.json``);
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
- ``convergence.json``: the end-of-run timestep convergence check of the elite, and the genome it
  replaced when the best failed it (``write_convergence``);
- ``run.log``: what happened, when.
"""

from __future__ import annotations

import math
import os
import platform
import shutil
import time
from pathlib import Path

import mujoco
import numpy as np
import tomli_w

from aquaevo._native import __version__
from aquaevo.creature.mjcf import MESH_FOLDER
from aquaevo.experiment.checkpoint import CHECKPOINT, PREVIOUS, library_versions
from aquaevo.experiment.errors import RunError
from aquaevo.experiment.settings import Settings, load_settings, settings_to_dict

CONFIG, HISTORY, ELITE, LOG = "config.toml", "history.csv", "elite.npz", "run.log"
CREATURE_FILE = "creature.xml"  # an MJCF creature's copy (its meshes in MESH_FOLDER)
CONVERGENCE = "convergence.json"  # the end-of-run timestep convergence check of the elite
RUN_FILES = (CONFIG, HISTORY, ELITE, CHECKPOINT, PREVIOUS, LOG, CONVERGENCE)
HEADER = "generation,best,mean,worst,diverged,elapsed_s,evaluations"
CONFIG_HEADER = "# aquaevo run: fully resolved settings (edit nothing: --resume checks them)\n"
COLUMNS = len(HEADER.split(","))


def versions() -> dict:
    return {"aquaevo": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            **{k: v for k, v in library_versions().items() if v},
            "python": platform.python_version(), "platform": platform.platform()}


def atomic_write(path: Path, write) -> None:
    """``write(f)`` into a binary file beside ``path``, then renamed onto it: a reader (or a
    crash) never meets a half-written file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> Path:
    """``text`` written to ``path`` atomically (``atomic_write``); returns the path."""
    atomic_write(path, lambda f: f.write(text.encode()))
    return Path(path)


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


def csv_line(row: np.ndarray) -> str:
    g, best, mean, worst, diverged, elapsed, evaluations = row
    return (f"{int(g)},{_format(best)},{_format(mean)},{_format(worst)},{int(diverged)},"
            f"{elapsed:.3f},{int(evaluations)}\n")


class RunLog:
    def __init__(self, path: Path) -> None:
        self.path = path

    def __call__(self, message: str) -> None:
        with open(self.path, "a") as f:
            f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {message}\n")


def write_elite(run_dir: Path, genome: np.ndarray, fitness: float, generation: int) -> None:
    atomic_write(run_dir / ELITE, lambda f: np.savez(
        f, genome=genome, fitness=np.float64(fitness), generation=np.int64(generation)))


def write_convergence(run_dir: Path, record: dict) -> None:
    """convergence.json: ``elite`` (the reported elite's fitness at dt, dt/2, dt/4, changes,
    ``passed``, ``fitness_told``, ``generation``), ``replaced`` (null, or the same for the
    best genome it replaced for failing the criterion, with its ``genome``) and
    ``candidates_checked``. Diverged values are null."""
    import json

    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    text = json.dumps(clean(record), indent=1).encode()
    atomic_write(run_dir / CONVERGENCE, lambda f: f.write(text))


ARCHIVE = "archive.csv"  # map-elites: one row per filled cell
ARCHIVE_GENOMES = "archive_genomes.npz"  # its elites' genomes (genome_id: the row)


def write_archive(run_dir: Path, elites: dict, descriptors: tuple[str, ...]) -> None:
    """archive.csv (columns ``cell`` "I,J", the descriptors, ``fitness``, ``genome_id``) and
    the genomes beside it, both replaced atomically."""
    import csv
    import io

    buf = io.StringIO()
    out = csv.writer(buf, lineterminator="\n")
    out.writerow(["cell", *descriptors, "fitness", "genome_id"])
    for k, (cell, measures, fitness) in enumerate(zip(elites["cell"], elites["measures"],
                                                      elites["fitness"], strict=True)):
        out.writerow([f"{cell[0]},{cell[1]}", *map(repr, map(float, measures)),
                      repr(float(fitness)), k])
    # the genomes with their cells and fitness, so that a reader can tell a pair of files
    # written by different generations (the files are replaced one after the other)
    atomic_write(run_dir / ARCHIVE_GENOMES, lambda f: np.savez(
        f, genomes=elites["genomes"], cells=np.asarray(elites["cell"], np.int64).reshape(-1, 2),
        fitness=np.asarray(elites["fitness"], np.float64)))
    text = buf.getvalue()
    atomic_write(run_dir / ARCHIVE, lambda f: f.write(text.encode()))


def read_archive(run_dir: Path) -> list[dict]:
    """The rows of archive.csv: ``cell`` (I, J), the descriptors, ``fitness``, ``genome_id``."""
    import csv

    path = run_dir / ARCHIVE
    if not path.exists():
        raise RunError(f"{run_dir} has no {ARCHIVE} (only a map-elites run keeps an archive)")
    rows = []
    with path.open() as f:
        for row in csv.DictReader(f):
            i, j = (int(v) for v in row.pop("cell").split(","))
            rows.append({"cell": (i, j), **{k: float(v) for k, v in row.items()
                                             if k != "genome_id"},
                         "genome_id": int(row["genome_id"])})
    return rows


def load_cell(run_dir: Path, cell: tuple[int, int], size: int) -> tuple[np.ndarray, dict]:
    """The genome of one cell's elite (``--cell I,J``) and its row of archive.csv."""
    rows = {r["cell"]: r for r in read_archive(run_dir)}
    if tuple(cell) not in rows:
        filled = ", ".join(f"{i},{j}" for i, j in sorted(rows)[:12])
        raise RunError(f"cell {cell[0]},{cell[1]} of {run_dir / ARCHIVE} holds no elite; filled "
                       f"cells: {filled}{' ...' if len(rows) > 12 else ''}")
    row = rows[tuple(cell)]
    k = row["genome_id"]
    with np.load(run_dir / ARCHIVE_GENOMES) as f:
        genomes, cells, fitness = f["genomes"], f["cells"], f["fitness"]
    if not (k < len(genomes) and tuple(cells[k]) == tuple(cell) and fitness[k] == row["fitness"]):
        raise RunError(f"{run_dir / ARCHIVE} and {ARCHIVE_GENOMES} are of different generations "
                       f"(a run writing them, or stopped between the two): run the command again, "
                       f"or resume the run")
    genome = np.asarray(genomes[k], dtype=np.float64)
    if genome.shape != (size,):
        raise RunError(f"{run_dir / ARCHIVE_GENOMES} holds genomes of {genome.shape} genes, the "
                       f"run's need {size}")
    return genome, {"fitness": row["fitness"], "cell": row["cell"]}


def write_history(run_dir: Path, rows: np.ndarray) -> None:
    with open(run_dir / HISTORY, "w") as f:
        f.write(HEADER + "\n")
        f.writelines(csv_line(r) for r in rows)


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
# (the ray's bend: its rear fins had servos until the passive bend became the default)
LEGACY_VALUES = {("brain", "limit_brake"): 0.0, ("creature", "bend", "ray"): "active"}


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


def refuse_existing(run_dir: Path, *, force: bool) -> None:
    """A RunError when ``run_dir`` cannot take a new run: not a directory, or it holds a run
    (unless ``force``)."""
    if run_dir.exists() and not run_dir.is_dir():
        raise RunError(f"--out {run_dir} exists and is not a directory")
    existing = [n for n in RUN_FILES if (run_dir / n).exists()]
    if existing and not force:
        raise RunError(f"{run_dir} already holds a run ({', '.join(existing)}); resume it with "
                       f"--resume {run_dir}, or start over with --force")


def prepare_new(run_dir: Path, settings: Settings, *, force: bool) -> Settings:
    """Create (or, with ``force``, empty) the run directory and write its config; the
    settings of the run (an MJCF creature: its copy in the run directory)."""
    refuse_existing(run_dir, force=force)
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in (*RUN_FILES, CHECKPOINT + ".tmp", ELITE + ".tmp", CREATURE_FILE):
        (run_dir / name).unlink(missing_ok=True)
    shutil.rmtree(run_dir / MESH_FOLDER, ignore_errors=True)
    doc = settings_to_dict(settings)
    if settings.creature.kind == "mjcf":  # the run keeps its own copy, relative to itself
        settings.creature.copy_into(run_dir)
        doc["creature"]["path"] = CREATURE_FILE
    doc["versions"] = versions()
    (run_dir / CONFIG).write_text(CONFIG_HEADER + tomli_w.dumps(doc))
    return saved_settings(run_dir)


def rewrite_generations(run_dir: Path, generations: int) -> None:
    """Set ``run.generations`` in the run's config.toml (every other value kept), atomically."""
    import tomllib

    doc = tomllib.loads((run_dir / CONFIG).read_text())
    doc.setdefault("run", {})["generations"] = int(generations)
    atomic_write_text(run_dir / CONFIG, CONFIG_HEADER + tomli_w.dumps(doc))


def first_missing(run_dir: Path) -> Path | None:
    """The outermost folder of ``run_dir``'s path that does not exist yet (what making it
    creates), or None."""
    missing = None
    for folder in (run_dir, *run_dir.parents):
        if folder.exists():
            break
        missing = folder
    return missing


def discard_new(run_dir: Path, created: Path | None) -> None:
    """Undo ``prepare_new`` for a run that could not start: its files go, and the folders it
    made (from ``run_dir`` up to ``created``, ``first_missing``'s) where nothing else is in
    them."""
    for name in (*RUN_FILES, CREATURE_FILE, CHECKPOINT + ".tmp", ELITE + ".tmp"):
        (run_dir / name).unlink(missing_ok=True)
    shutil.rmtree(run_dir / MESH_FOLDER, ignore_errors=True)
    if created is None:
        return
    for folder in (run_dir, *run_dir.parents):
        try:
            folder.rmdir()
        except OSError:  # not empty: the user's files stay
            return
        if folder == created:
            return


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
