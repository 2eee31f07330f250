"""checkpoint.npz: everything a run needs to continue exactly (format in
aquaevo/experiment/rundir.py's docstring and docs/reference/run-directory.md), written
atomically, read back with one clear error; the newest intact one of a run directory."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aquaevo.experiment.errors import RunError

CHECKPOINT, PREVIOUS = "checkpoint.npz", "checkpoint.prev.npz"
COLUMNS = 7  # of history.csv: generation,best,mean,worst,diverged,elapsed_s,evaluations
FORMAT = 2  # of checkpoint.npz


def library_versions() -> dict:
    """The optimizer libraries' versions (their pickled states are read by the same versions)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("cma", "nevergrad"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


@dataclass
class Checkpoint:
    kind: str  # the optimizer's
    state: dict  # its state_dict()
    history: np.ndarray  # (generations done, 7)
    elapsed: float  # s of wall time spent in generations so far
    lights: dict | None = None  # a multi-light run's TrainingLights state
    cache: dict | None = None  # the evaluator's reuse cache (Evaluator.cache_state())

    @property
    def done(self) -> int:
        return len(self.history)

    @property
    def evaluations(self) -> int:
        return int(self.history[-1, 6]) if len(self.history) else 0


def save_checkpoint(run_dir: Path, ck: Checkpoint) -> None:
    plain = {k: v for k, v in ck.state.items() if not isinstance(v, np.ndarray)}
    arrays = {f"opt.{k}": v for k, v in ck.state.items() if isinstance(v, np.ndarray)}
    meta = {"format": FORMAT, "optimizer": ck.kind, "state": plain, "elapsed": ck.elapsed,
            "libraries": library_versions()}
    if ck.lights is not None:
        meta["lights"] = ck.lights
    if ck.cache is not None:
        meta["cache_lights"] = ck.cache["lights"]
        arrays["cache.genomes"], arrays["cache.fitness"] = (ck.cache["genomes"],
                                                            ck.cache["fitness"])
    meta = json.dumps(meta)

    def write(f):
        np.savez(f, history=ck.history, meta=np.array(meta), **arrays)

    target, previous = run_dir / CHECKPOINT, run_dir / PREVIOUS
    tmp = target.with_name(target.name + ".tmp")
    with open(tmp, "wb") as f:
        write(f)
    if target.exists():
        os.replace(target, previous)
    os.replace(tmp, target)


def load_checkpoint(path: Path) -> Checkpoint:
    """Raises RunError if the file is missing or corrupted."""
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            if meta.get("format", 1) != FORMAT:
                raise OldFormat
            saved_libs = meta.get("libraries", {})
            state = dict(meta["state"])
            state.update({k[4:]: z[k] for k in z.files if k.startswith("opt.")})
            cache = None
            if "cache.genomes" in z.files:
                cache = {"genomes": z["cache.genomes"], "fitness": z["cache.fitness"],
                         "lights": meta.get("cache_lights")}
            history = z["history"]
        if history.ndim != 2 or history.shape[1] != COLUMNS:
            raise ValueError("history has the wrong shape")
        if meta["optimizer"] in PICKLED:
            library = PICKLED[meta["optimizer"]]
            now, then = library_versions()[library], saved_libs.get(library)
            if then is not None and then != now:  # (None: not recorded; the pickle decides)
                raise OldCheckpoint(
                    f"{path} holds a {library} {then} optimizer state, but {library} {now} is "
                    f"installed: install {library}=={then} to resume this run")
        return Checkpoint(meta["optimizer"], state, history, float(meta["elapsed"]),
                          meta.get("lights"), cache)
    except OldCheckpoint:
        raise
    except OldFormat:
        raise OldCheckpoint(f"{path} was written by an aquaevo from before history.csv's "
                       f"'evaluations' column (checkpoint format 1): it cannot be resumed, "
                       f"since its evaluations so far are unknown; replay, report and analyze "
                       f"still read the run") from None
    except FileNotFoundError:
        raise RunError(f"no checkpoint at {path}") from None
    except Exception as err:  # a truncated or garbled file: zipfile, json, key or value errors
        raise RunError(f"checkpoint {path} is corrupted ({type(err).__name__}: {err})") from None


CHECKPOINT_BYTES = 8 << 20  # an optimizer state up to this size is saved every generation


def checkpoint_every(state_bytes: int) -> int:
    """Generations between checkpoints: 1, or for a large optimizer state (full CMA-ES keeps two
    n x n matrices: 66 MB at 2,033 genes) one checkpoint per CHECKPOINT_BYTES of it, so that
    writing it stays a small part of the time. A resume recomputes the generations after the
    last checkpoint, identically (evaluation is deterministic)."""
    return max(1, math.ceil(state_bytes / CHECKPOINT_BYTES))


class OldFormat(Exception):
    pass


class OldCheckpoint(RunError):
    """A checkpoint that this installation cannot continue (its format or library versions)."""


PICKLED = {"cmaes": "cma", "sep-cmaes": "cma", "nevergrad": "nevergrad"}  # kind -> library


def newest_checkpoint(run_dir: Path, log: Callable[[str], None], kind: str) -> Checkpoint | None:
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
                       f"done are in {run_dir / 'history.csv'}")
    return None
