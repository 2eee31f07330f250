"""Seeing the swimming: replay (page, MP4, moved light), report figures, in a real browser."""

import json
import re
import shutil
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from aquaevo.evaluate import record
from aquaevo.experiment.rundir import load_elite, saved_settings
from aquaevo.measure.convergence import timestep_convergence
from aquaevo.task.world import build_world
from aquaevo.tools.report import actuator_series, plot_actuators, plot_snapshots, snapshot_steps

from browser import Browser, chromium_path
from conftest import small_run_config

CONFIG = small_run_config(steps=120, generations=3)


def aquaevo(*args, check=True):
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                         capture_output=True, text=True)
    if check and out.returncode != 0:
        raise AssertionError(out.stderr + out.stdout)
    return out


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    (tmp / "small.toml").write_text(CONFIG)
    aquaevo("evolve", "--config", tmp / "small.toml", "--out", tmp / "run", "--quiet")
    return tmp / "run"


def test_replay_reproduces_the_recorded_fitness_and_writes_the_page(run_dir):
    out = aquaevo("replay", run_dir)
    assert "identical, bit for bit" in out.stdout
    fitness = float(re.search(r"^fitness (\S+)", out.stdout, re.M).group(1))
    with np.load(run_dir / "elite.npz") as z:
        assert fitness == float(z["fitness"])
    page = (run_dir / "replay.html").read_text()
    assert "window.OrbitControls" in page and "<script src" not in page
    assert 'type="module"' not in page  # inlined classic scripts: works from file://


def test_moved_light_changes_the_episode(run_dir, tmp_path):
    moved = tmp_path / "moved"
    shutil.copytree(run_dir, moved)
    out = aquaevo("replay", moved, "--light", "0,5,5.5")
    assert "recorded fitness" not in out.stdout  # another task: no comparison claimed
    page = (moved / "replay.html").read_text()
    assert '"light":[0.0,5.0,5.5]' in page
    bad = aquaevo("replay", moved, "--light", "1,2", check=False)
    assert bad.returncode == 2 and "expected X,Y,Z" in bad.stderr


def test_video_has_the_expected_frames_and_size(run_dir, tmp_path):
    copy = tmp_path / "video"
    shutil.copytree(run_dir, copy)
    out = aquaevo("replay", copy, "--video")
    assert "61 frames" in out.stdout  # 120 steps at 60 Hz, a frame every 2 steps (30 fps)
    frames = list(iio.imiter(copy / "elite.mp4"))
    assert len(frames) == 61
    assert frames[0].shape == (480, 640, 3)
    assert not np.array_equal(frames[0], frames[-1])


def test_report_figures_and_their_data(run_dir):
    out = aquaevo("report", run_dir)
    assert f"report: {run_dir / 'report.html'}" in out.stdout
    for name in ("fitness", "actuators", "snapshots", "trajectory", "phototaxis"):
        img = iio.imread(run_dir / "figures" / f"{name}.png")
        assert img.shape[0] > 100 and img.std() > 5, name
    html = (run_dir / "report.html").read_text()
    assert 'href="replay.html"' in html and "figures/actuators.png" in html
    assert "figures/phototaxis.png" in html
    held = json.loads(aquaevo("phototaxis", run_dir, "--json").stdout)
    assert f"{100 * held['success_rate']:.0f} % of 32 reached (seed {held['seed']}" in html
    # the timestep convergence check, with the same figures as the criterion's
    conv = timestep_convergence(load_elite(run_dir, 2033)[0], saved_settings(run_dir).episode)
    cell = re.search(r'<td id="convergence" class="(pass|fail)">([^<]*)</td>', html)
    assert cell and cell.group(1) == ("pass" if conv["passed"] else "fail")
    assert f"at dt/4 {conv['fitness_quarter_dt']:.2f}" in cell.group(2)
    # what actuators.png plots is the recorded servo commands, steps 0-100
    settings = saved_settings(run_dir).episode
    world = build_world(settings)
    genome, _ = load_elite(run_dir, settings.layout.size)
    rec = record(genome, world=world)
    fig = plot_actuators(rec, run_dir / "figures" / "check.png")
    steps, target = actuator_series(rec)
    assert steps.tolist() == list(range(101))
    for i, line in enumerate(fig.axes[0].lines):
        np.testing.assert_array_equal(line.get_xdata(), steps)
        np.testing.assert_array_equal(line.get_ydata(), rec.target[:101, i])
    assert snapshot_steps(900) == [0, 150, 300, 450, 600, 750, 900]
    assert plot_snapshots(world, genome, run_dir / "figures" / "s.png") == [0]  # 120 steps


def test_report_works_on_a_run_in_progress(run_dir, tmp_path):
    partial = tmp_path / "partial"
    shutil.copytree(run_dir, partial)
    lines = (partial / "history.csv").read_text().splitlines()
    (partial / "history.csv").write_text("\n".join(lines[:2]) + "\n")  # one generation so far
    (partial / "replay.html").unlink()
    aquaevo("report", partial)
    assert (partial / "replay.html").exists()
    page = (partial / "report.html").read_text()
    assert "<th>generations done</th><td>1 (" in page and " evaluations: episodes" in page
    assert "<th>optimizer</th><td>ga</td>" in page


@pytest.mark.skipif(chromium_path() is None,
                    reason="chromium is not installed (make setup installs Debian's chromium "
                           "when run as root)")
def test_replay_page_draws_and_plays_in_headless_chromium(tmp_path):
    # a 10 s episode, so that a slow page load cannot reach its end before the screenshots
    (tmp_path / "long.toml").write_text(small_run_config(steps=600, generations=1))
    run_dir = tmp_path / "long"
    aquaevo("evolve", "--config", tmp_path / "long.toml", "--out", run_dir, "--quiet")
    aquaevo("replay", run_dir)
    browser = Browser()
    try:
        browser.open((run_dir / "replay.html").as_uri(), wait=0.6)
        first = iio.imread(browser.screenshot())
        frame1 = browser.evaluate("window.__replayFrame")
        browser.pump(0.6)
        second = iio.imread(browser.screenshot())
        frame2 = browser.evaluate("window.__replayFrame")
        assert browser.evaluate("typeof THREE") == "object"
        assert browser.evaluate("document.querySelectorAll('canvas').length") == 1
    finally:
        browser.close()
    assert browser.errors == []
    assert [u for u in browser.requests if not u.startswith("file:")] == []  # offline
    canvas = first[:500, :, :3].astype(float)
    assert canvas.std() > 10  # not blank
    assert 600 > frame2 > frame1 >= 0  # it plays by itself
    assert not np.array_equal(first, second)


@pytest.mark.skipif(chromium_path() is None,
                    reason="chromium is not installed (make setup installs Debian's chromium "
                           "when run as root)")
def test_replay_page_draws_a_mesh_creature_in_headless_chromium(tmp_path):
    """The example MJCF creature: boxes, a sphere and a triangle mesh, all drawn."""
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "creature.xml"
    (tmp_path / "small.toml").write_text(small_run_config(steps=300, generations=1))
    run_dir = tmp_path / "mesh"
    aquaevo("evolve", "--config", tmp_path / "small.toml", "--creature", example, "--out",
            run_dir, "--quiet")
    aquaevo("replay", run_dir)
    browser = Browser()
    try:
        browser.open((run_dir / "replay.html").as_uri(), wait=0.6)
        drawn = browser.evaluate("JSON.stringify(window.__geoms)")
        shot = iio.imread(browser.screenshot())
    finally:
        browser.close()
    assert browser.errors == []
    import json

    assert json.loads(drawn) == {"box": 2, "sphere": 1, "mesh": 1, "triangles": 12}
    assert shot[:500, :, :3].astype(float).std() > 10


def test_analyze_takes_a_moved_light(run_dir):
    import json

    default = json.loads(aquaevo("analyze", run_dir, "--json").stdout)
    same = json.loads(aquaevo("analyze", run_dir, "--json", "--light", "5.5,5,0").stdout)
    assert same == default and default["light"] == [5.5, 5.0, 0.0]
    moved = json.loads(aquaevo("analyze", run_dir, "--json", "--light", "0,5,5.5").stdout)
    assert moved["light"] == [0.0, 5.0, 5.5]
    assert moved["fitness"] != default["fitness"]
    assert moved["motionless_fitness"] != default["motionless_fitness"]
    bad = aquaevo("analyze", run_dir, "--light", "1,2", check=False)
    assert bad.returncode == 2 and "expected X,Y,Z in metres" in bad.stderr
