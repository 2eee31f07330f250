"""Run directories written before the packages were regrouped (tests/data/old-runs, made by
tests/data/make_old_runs.sh with the commit in old-runs/COMMIT) still resume, replay and analyse,
giving what the code of that time gave: a GA, a CMA-ES (its checkpoint pickles
``aquaevo.optim.cmaes._Normal``) and a nevergrad run.

On the machine that wrote them the results are equal bit for bit; the comparison allows a
relative 1e-9 so that a machine whose libm rounds a last bit differently still passes, while any
change of behaviour (another random stream, another optimizer state) is off by far more.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aquaevo.evaluate import record
from aquaevo.experiment.run import evolve
from aquaevo.experiment.rundir import load_elite, read_history, saved_settings
from aquaevo.measure.analysis import analyze
from aquaevo.task.world import build_world

OLD = Path(__file__).parent / "data" / "old-runs"
KINDS = ("ga", "cmaes", "nevergrad")
RTOL = 1e-9


def _copy(kind: str, tmp_path: Path) -> Path:
    run = tmp_path / kind
    shutil.copytree(OLD / kind, run, ignore=shutil.ignore_patterns("expected-*"))
    return run


def _close(a, b, where: str) -> None:
    """JSON-like documents equal, numbers to RTOL."""
    if isinstance(a, dict):
        assert set(a) == set(b), where
        for k in a:
            _close(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and not isinstance(b, bool):
        assert b is not None and np.isclose(a, b, rtol=RTOL, atol=0), (where, a, b)
    else:
        assert a == b, (where, a, b)


@pytest.mark.parametrize("kind", KINDS)
def test_an_old_run_extended_and_resumed_continues_as_it_did_before(kind, tmp_path):
    run = _copy(kind, tmp_path)
    config = run / "config.toml"
    config.write_text(re.sub(r"(?m)^generations = 2$", "generations = 4", config.read_text()))
    summary = evolve(None, run, resume=True, threads=2, progress=False)
    assert summary["generations"] == 4
    got = np.delete(read_history(run), 5, axis=1)  # every column but elapsed_s
    expected = np.loadtxt(OLD / kind / "expected-history.csv", delimiter=",", skiprows=1)
    assert got.shape == expected.shape == (4, 6)
    ints = [0, 4, 5]  # generation, diverged, evaluations
    assert got[:, ints].tolist() == expected[:, ints].tolist()
    np.testing.assert_allclose(got[:, 1:4], expected[:, 1:4], rtol=RTOL, atol=0)


@pytest.mark.parametrize("kind", KINDS)
def test_an_old_run_replays_its_elite_and_analyses_as_before(kind, tmp_path):
    run = _copy(kind, tmp_path)
    settings = saved_settings(run).episode
    genome, info = load_elite(run, settings.layout.size)
    rec = record(genome, world=build_world(settings))
    assert np.isclose(rec.fitness, info["fitness"], rtol=RTOL, atol=0)
    doc = json.loads(json.dumps(analyze(genome, settings)))
    _close(doc, json.loads((OLD / kind / "expected-analysis.json").read_text()), kind)
    # the command replays it too, and writes its page
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", "replay", str(run)],
                         capture_output=True, text=True)
    assert out.returncode in (0, 1) and "recorded fitness" in out.stdout, out.stderr
    assert (run / "replay.html").stat().st_size > 100_000


def test_a_ray_run_from_before_the_passive_bend_loads_as_the_four_servo_ray(tmp_path):
    """A run directory's config.toml holds every key of its time: a ray run from before
    ``creature.bend`` has none, and is the four-servo ray it was (its elite's genome fits, its
    fitness replays bit for bit, it resumes as a run of the active ray does); a user's config
    without the key gets today's default, the passive ray; another kind gets no such key."""
    from aquaevo.creature import RayDesign
    from aquaevo.experiment.settings import Settings, load_settings, replace_settings

    base = replace_settings(Settings(creature=RayDesign(bend="active")),
                            ga={"population": 6, "elite": 2, "parents": 2, "random": 1},
                            task={"steps": 60}, run={"generations": 3})
    evolve(base, tmp_path / "whole", threads=2, progress=False)
    evolve(replace_settings(base, run={"generations": 2}), tmp_path / "old", threads=2,
           progress=False)
    config = tmp_path / "old" / "config.toml"
    text = re.sub(r"(?m)^bend(_frequency)? = .*\n", "", config.read_text())
    assert "bend = " not in text and "bend_range = " in text
    config.write_text(text.replace("generations = 2", "generations = 3"))
    settings = saved_settings(tmp_path / "old")
    assert settings.creature == RayDesign(bend="active")
    genome, info = load_elite(tmp_path / "old", settings.episode.layout.size)
    assert record(genome, settings.episode).fitness == info["fitness"]
    evolve(None, tmp_path / "old", resume=True, threads=2, progress=False)
    np.testing.assert_array_equal(np.delete(read_history(tmp_path / "old"), 5, axis=1),
                                  np.delete(read_history(tmp_path / "whole"), 5, axis=1))
    user = tmp_path / "user.toml"
    user.write_text('[creature]\nkind = "ray"\n')
    assert load_settings(user).creature == RayDesign()  # (the passive ray)
    eel = tmp_path / "eel.toml"
    eel.write_text('[creature]\nkind = "eel"\n')
    assert load_settings(eel, legacy={("creature", "bend", "ray"): "active"}).creature.kind \
        == "eel"  # (an eel has no bend key: it gets none)
