"""``aquaevo sweep``: every (config, seed) pair a normal run directory, then a summary.

``DIR/<config file stem>-seed<S>/`` for each pair (``default-seed<S>`` without ``--config``); a run
already finished is kept, an unfinished one resumes, and each elite is analysed into
``DIR/<run>/analysis.json`` (what ``aquaevo analyze --json`` prints). ``DIR/summary.csv`` has one
row per run directory in DIR: ``config``, ``seed``, then every scalar of the analysis (nested keys
joined with dots, e.g. ``wave.frequency_hz``); ``DIR/summary.md`` the same as a table, with each
config's medians. Locally the runs go one after another; on Ray (``backend="ray"``) they go to the
cluster side by side, each a Ray task of ``threads`` CPUs running the run with the local backend
(so its history is the same bit for bit), writing to DIR (on a multi-node cluster DIR must be on a
file system every node sees).
"""

from __future__ import annotations

import csv
import json
import math
import re
import statistics
from dataclasses import dataclass, replace
from pathlib import Path

from aquaevo._native import load_plugins
from aquaevo.experiment.checkpoint import CHECKPOINT
from aquaevo.experiment.errors import ClusterLost, RunError
from aquaevo.experiment.run import evolve
from aquaevo.experiment.rundir import (
    CONFIG,
    HISTORY,
    load_elite,
    read_history,
    saved_settings,
    settings_difference,
)
from aquaevo.experiment.settings import (
    Settings,
    load_settings,
    replace_settings,
    with_overrides,
)

ANALYSIS = "analysis.json"


def parse_seeds(spec: str) -> list[int]:
    """``0-9``, ``0,3,7-9`` -> sorted distinct seeds; a bad spec raises ValueError naming it."""
    seeds: set[int] = set()
    for part in spec.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
            raise ValueError(f"--seeds {spec!r}: {part!r} is not a seed or a range lo-hi "
                             f"(e.g. 0-9 or 0,3,7-9)")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        seeds.update(range(lo, hi + 1))
    return sorted(seeds)


@dataclass(frozen=True)
class Job:
    name: str  # <stem>-seed<S>
    config: str  # the stem
    seed: int
    settings: Settings


def plan(configs: list[str], seeds: list[int], overrides: dict | None = None) -> list[Job]:
    """The (config, seed) pairs; configs are read (and checked) now, before any run starts;
    ``overrides``: the run flags applied to every pair (``with_overrides``)."""
    named: dict[str, Settings] = {}
    if not configs:
        named["default"] = Settings()
    for path in configs:
        stem = Path(path).stem
        if stem in named:
            raise ValueError(f"two configs have the stem {stem!r} (run directories are named "
                             f"<stem>-seed<S>): rename one")
        named[stem] = load_settings(path)
    named = {stem: with_overrides(st, **(overrides or {})) for stem, st in named.items()}
    return [Job(f"{stem}-seed{s}", stem, s, replace_settings(st, run={"seed": s}))
            for stem, st in named.items() for s in seeds]


def finished(run_dir: Path) -> bool:
    try:
        return len(read_history(run_dir)) >= saved_settings(run_dir).run.generations
    except (OSError, ValueError, RunError):
        return False


def run_job(job: Job, out: Path, threads: int | None, progress: bool = False) -> str:
    """Run (or resume, or keep) one job and analyse its elite; returns what was done."""
    run_dir = out / job.name
    extended = False
    if (run_dir / CONFIG).exists():
        saved = saved_settings(run_dir)
        if saved.creature.kind == job.settings.creature.kind == "mjcf" and \
                saved.creature.sha256 == job.settings.creature.sha256:  # the run's own copy
            job = replace(job, settings=replace(job.settings, creature=saved.creature))
        if saved != job.settings:
            extended = replace_settings(
                saved, run={"generations": job.settings.run.generations}) == job.settings \
                and job.settings.run.generations > saved.run.generations
            if not extended:
                raise RunError(f"{run_dir} was run with other settings than its config now "
                               "gives (" + "; ".join(settings_difference(saved, job.settings))
                               + "): move it away, or sweep into another --out")
    if extended:  # more generations: evolve extends it (or says why it cannot)
        evolve(job.settings, run_dir, threads=threads, resume=True, progress=progress)
        done = f"resumed (extended to {job.settings.run.generations} generations)"
    elif finished(run_dir):
        done = "kept"
    elif (run_dir / CHECKPOINT).exists() or (run_dir / "checkpoint.prev.npz").exists():
        evolve(job.settings, run_dir, threads=threads, resume=True, progress=progress)
        done = "resumed"
    else:
        evolve(job.settings, run_dir, threads=threads, force=True, progress=progress)
        done = "ran"
    analysis = run_dir / ANALYSIS
    elite = run_dir / "elite.npz"
    if not analysis.exists() or analysis.stat().st_mtime < elite.stat().st_mtime:
        from aquaevo.measure.analysis import analyze

        settings = saved_settings(run_dir)
        genome, _ = load_elite(run_dir, settings.episode.genome_size)
        episode, genome = settings.episode.body_of(genome)
        analysis.write_text(json.dumps(analyze(genome, episode), indent=2) + "\n")
    return done


def _run_job_remote(job: Job, out: str, threads: int) -> tuple[str, str | None]:
    load_plugins()  # in the Ray worker (idempotent)

    try:
        return job.name, run_job(job, Path(out), threads)
    except Exception as err:  # reported by the driver, by run
        return job.name, f"error: {type(err).__name__}: {err}"


def sweep(configs: list[str], seeds: list[int], out: Path, *, threads: int | None = None,
          backend=None, report=print, overrides: dict | None = None) -> list[str]:
    """Every job; returns the names of the failed runs (and writes the summary).
    ``overrides``: the run flags (generations, population, creature, optimizer) for every
    pair. A run directory of a pair that holds a run of other settings fails that pair, with
    one line naming the difference, unless the only difference is more generations: then it is
    extended."""
    jobs = plan(configs, seeds, overrides)
    failed = []
    if backend is None or backend.kind == "local":
        out.mkdir(parents=True, exist_ok=True)
        for job in jobs:
            try:
                report(f"{job.name}: {run_job(job, out, threads)}")
            except Exception as err:
                failed.append(job.name)
                report(f"{job.name}: FAILED: {err}")
    else:
        failed = _sweep_on_ray(jobs, out, threads or 1, backend, report)
    write_summary(out, exclude=set(failed))
    return failed


def _sweep_on_ray(jobs, out, threads, backend, report) -> list[str]:
    from aquaevo.evaluate.ray import RayError, start_ray, wait_all

    try:
        ray, where, stop = start_ray(backend.address)
    except RayError as err:
        raise RunError(str(err)) from None
    out.mkdir(parents=True, exist_ok=True)  # (only once the cluster is joined)
    try:
        node_cpus = [int(n["Resources"].get("CPU", 0)) for n in ray.nodes() if n["Alive"]]
        if threads > max(node_cpus, default=0):
            raise RunError(f"a run of {threads} threads needs {threads} CPUs on one node; the "
                           f"largest node of {where} has {max(node_cpus, default=0)}")
        task = ray.remote(_run_job_remote).options(num_cpus=threads, max_retries=3)
        refs = {task.remote(job, str(out.resolve()), threads): job.name for job in jobs}
        failed = []
        pending = list(refs)
        while pending:
            try:
                ready, pending = wait_all(ray, pending, where, num_returns=1)
            except RayError as err:
                stop = lambda: None  # noqa: E731  (the cluster is gone: stopping could hang)
                raise ClusterLost(f"{err}; the runs finished so far are kept: run the sweep "
                                  f"again to continue") from None
            try:
                name, done = ray.get(ready[0])
            except ray.exceptions.RayError as err:
                name, done = refs[ready[0]], f"error: {str(err).splitlines()[0]}"
            if done.startswith("error:"):
                failed.append(name)
                report(f"{name}: FAILED: {done[7:]}")
            else:
                report(f"{name}: {done} (on Ray)")
        return failed
    finally:
        stop()


def _flatten(doc: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in doc.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        elif isinstance(value, bool) or value is None or isinstance(value, int | float | str):
            out[name] = value
    return out


def write_summary(out: Path, exclude: set[str] = frozenset()) -> list[dict]:
    """Every run directory in ``out`` with its analysis (also those of earlier sweeps into the
    same directory), less ``exclude`` (the runs that failed this time)."""
    rows = []
    for run_dir in sorted(out.glob("*-seed*")):
        if run_dir.name in exclude or not (run_dir / ANALYSIS).exists() \
                or not (run_dir / HISTORY).exists():
            continue
        config, seed = run_dir.name.rsplit("-seed", 1)
        if not seed.isdigit():
            continue
        rows.append({"config": config, "seed": int(seed),
                     **_flatten(json.loads((run_dir / ANALYSIS).read_text()))})
    rows.sort(key=lambda r: (r["config"], r["seed"]))
    keys = ["config", "seed"]
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)

    def cell(v) -> str:
        if isinstance(v, float):
            return "inf" if math.isinf(v) else f"{v:.4g}"
        return "" if v is None else str(v)

    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for config in sorted({r["config"] for r in rows}):
        mine = [r for r in rows if r["config"] == config]
        lines += ["| " + " | ".join(cell(r.get(k)) for k in keys) + " |" for r in mine]
        med = []
        for k in keys[2:]:
            vals = [r[k] for r in mine if isinstance(r.get(k), int | float)
                    and not isinstance(r.get(k), bool) and math.isfinite(r[k])]
            med.append(cell(statistics.median(vals)) if vals else "")
        lines.append(f"| **{config}** | **median** | " + " | ".join(med) + " |")
    (out / "summary.md").write_text(
        f"# sweep summary: {len(rows)} runs (one row each; then each config's medians)\n\n"
        + "\n".join(lines) + "\n")
    return rows
