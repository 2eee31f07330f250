"""The Python API (aquaevo.evolve, load_run, Run) and the command line's traps: a light import,
help from the registries, --out for replay and report, extending a finished run, the sweep's run
flags, negative vectors, Ctrl-C."""

import json
import signal
import subprocess
import sys
import time
from dataclasses import fields

import numpy as np
import pytest

import aquaevo
from aquaevo.experiment.errors import RunError

SMALL = ("[ga]\npopulation = 8\nelite = 2\nparents = 2\nrandom = 2\n[task]\nsteps = 40\n"
         "{extra}[run]\ngenerations = {generations}\n")


def cli(*args, check=True):
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                         capture_output=True, text=True)
    if check and out.returncode != 0:
        raise AssertionError(out.stderr + out.stdout)
    return out


def config(tmp_path, generations=3, extra=""):
    path = tmp_path / f"small-{generations}-{abs(hash(extra))}.toml"
    path.write_text(SMALL.format(generations=generations, extra=extra))
    return path


def without_elapsed(run):
    h = run.history
    return {k: v for k, v in h.items() if k != "elapsed_s"}


def test_import_aquaevo_is_light():
    code = ("import sys, aquaevo; heavy = [m for m in sys.modules if m.split('.')[0] in "
            "('ray', 'matplotlib', 'ribs', 'torch') or m in ('aquaevo.gym.envs', "
            "'aquaevo.evaluate.record', 'aquaevo.api', 'aquaevo.experiment')]; "
            "print(heavy); assert not heavy; import gymnasium; "
            "assert 'aquaevo/Fish-v0' in gymnasium.registry; print(aquaevo.evolve.__module__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.split()[-1] == "aquaevo.api"


def test_evolve_load_and_evaluate_to_the_bit(tmp_path):
    run = aquaevo.evolve(config(tmp_path), out=tmp_path / "r", seed=2)
    assert isinstance(run, aquaevo.Run) and run.settings.run.seed == 2
    h = run.history
    assert list(h) == ["generation", "best", "mean", "worst", "diverged", "elapsed_s",
                       "evaluations"]
    assert np.array_equal(h["generation"], [0, 1, 2]) and np.all(h["best"] <= h["mean"])
    again = aquaevo.load_run(tmp_path / "r")
    assert np.array_equal(again.elite, run.elite) and again.elite.dtype == np.float64
    assert run.evaluate() == run.elite_fitness == float(h["best"].min())
    # the CLI's run is the API's, bit for bit
    cli("evolve", "--config", config(tmp_path), "--seed", 2, "--out", tmp_path / "c", "--quiet")
    assert {k: v.tolist() for k, v in without_elapsed(aquaevo.load_run(tmp_path / "c")).items()} \
        == {k: v.tolist() for k, v in without_elapsed(run).items()}
    analysis = json.loads(cli("analyze", tmp_path / "r", "--json").stdout)
    assert analysis == json.loads(json.dumps(run.analyze()))


@pytest.mark.parametrize(("overrides", "message"), [
    ({"generation": 3}, "unknown setting 'generation'; the run's overrides are: seed, "
                        "generations"),
    ({"generations": "3"}, "generations must be a whole number, got '3'"),
    ({"generations": 0}, "run.generations must be an integer >= 1, got 0"),
    ({"seed": True}, "seed must be a whole number, got True"),
    ({"optimizer": "pso"}, "optimizer must be one of ga, cmaes"),
    ({"creature": "tuna"}, "--creature must be one of flatfish"),
])
def test_evolve_checks_its_overrides_as_the_cli_does(tmp_path, overrides, message):
    with pytest.raises(ValueError, match=message) as err:
        aquaevo.evolve(out=tmp_path / "r", **overrides)
    assert "\n" not in str(err.value) and not (tmp_path / "r").exists()
    with pytest.raises(RunError, match="holds no run"):
        aquaevo.load_run(tmp_path / "nothing")


def test_a_multi_light_elite_is_evaluated_on_its_generations_lights(tmp_path):
    """The elite's fitness is the mean over its generation's K lights of eq. (4) over a
    motionless body's: drawn again from the run's light stream, equal to the bit; replay says
    so too (with task.light alone it would differ)."""
    cfg = config(tmp_path, generations=4, extra="n_lights = 3\nresample_lights = true\n")
    cfg.write_text(cfg.read_text().replace("[task]\nsteps = 40\nn_lights",
                                           "[task]\nsteps = 40\nn_lights"))
    run = aquaevo.evolve(cfg, out=tmp_path / "r", seed=1)
    assert run.settings.task.multi_light
    assert run.evaluate() == run.elite_fitness
    if run.elite_generation < 3:  # another generation's lights give another fitness
        assert run.evaluate(run.elite, generation=3) != run.elite_fitness
    out = cli("replay", tmp_path / "r", "--out", tmp_path / "page")
    assert "identical, bit for bit over the 3 lights of its generation" in out.stdout


def test_replay_and_report_write_where_out_says_and_nothing_half_written(tmp_path):
    run = aquaevo.evolve(config(tmp_path, generations=2), out=tmp_path / "r")
    before = sorted(p.name for p in (tmp_path / "r").iterdir())
    out = cli("replay", tmp_path / "r", "--out", tmp_path / "pages")
    assert "identical, bit for bit" in out.stdout
    out = cli("report", tmp_path / "r", "--out", tmp_path / "pages")
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == before
    pages = tmp_path / "pages"
    assert {p.name for p in pages.iterdir()} == {"replay.html", "report.html", "figures"}
    html = (pages / "report.html").read_text()
    assert 'href="replay.html"' in html and 'href="../r/history.csv"' in html
    assert not [p for p in pages.rglob("*") if ".tmp" in p.name]
    r = run.replay(tmp_path / "api")
    assert r.page == tmp_path / "api" / "replay.html" and r.identical and r.video is None


@pytest.mark.parametrize("optimizer", ["ga", "cmaes", "map-elites"])
def test_extending_a_finished_run_equals_a_run_asked_for_more_from_the_start(tmp_path,
                                                                            optimizer):
    if optimizer == "map-elites":
        extra = ('[creature]\nkind = "chain"\n[morphology]\nevolve = true\n[brain]\nhidden = 4\n'
                 '[optimizer]\nkind = "map-elites"\n[map_elites]\npopulation = 8\n'
                 'emitters = 2\ncells = [5, 5]\n')
    else:
        extra = f'[optimizer]\nkind = "{optimizer}"\n[cmaes]\npopulation = 8\n'
    n = 4 if optimizer == "ga" else 2  # (the GA's end-of-run check replaces its elite)
    short, whole = config(tmp_path, n // 2, extra), config(tmp_path, n, extra)
    for path in (short, whole):  # (fewer end-of-run candidates: each body is compiled anew)
        path.write_text(path.read_text().replace("[run]\n", "[run]\nconverged_candidates = 2\n"))
    cli("evolve", "--config", whole, "--out", tmp_path / "whole", "--quiet")
    cli("evolve", "--config", short, "--out", tmp_path / "ext", "--quiet")
    if optimizer == "ga":  # as if the end-of-run check had made a candidate the elite: the
        # extension goes on from the checkpoint's best, not from elite.npz
        from aquaevo.experiment.rundir import write_elite

        other = aquaevo.load_run(tmp_path / "ext").elite + 0.25
        write_elite(tmp_path / "ext", other, 1e9, n // 2 - 1)
    out = cli("evolve", "--resume", tmp_path / "ext", "--generations", n, "--quiet")
    assert f"finished {n} generations" in out.stdout
    a, b = aquaevo.load_run(tmp_path / "whole"), aquaevo.load_run(tmp_path / "ext")
    assert a.settings == b.settings
    assert {k: v.tolist() for k, v in without_elapsed(a).items()} == \
        {k: v.tolist() for k, v in without_elapsed(b).items()}
    assert np.array_equal(a.elite, b.elite) and a.elite_fitness == b.elite_fitness
    assert a.elite_generation == b.elite_generation
    assert json.loads((tmp_path / "whole" / "convergence.json").read_text()) == \
        json.loads((tmp_path / "ext" / "convergence.json").read_text())
    out = cli("evolve", "--resume", tmp_path / "ext", "--generations", n - 1, check=False)
    assert out.returncode == 2 and "would shorten it" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_a_nevergrad_run_cannot_be_extended_and_says_why(tmp_path):
    cfg = config(tmp_path, 1, '[optimizer]\nkind = "nevergrad"\n[nevergrad]\npopulation = 8\n')
    cli("evolve", "--config", cfg, "--out", tmp_path / "ng", "--quiet")
    out = cli("evolve", "--resume", tmp_path / "ng", "--generations", 2, check=False)
    assert out.returncode == 2 and "nevergrad's optimizers fix their budget" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert "generations = 1" in (tmp_path / "ng" / "config.toml").read_text()
    out = cli("sweep", "--config", cfg, "--seeds", "0", "--out", tmp_path / "s", "--quiet")
    out = cli("sweep", "--config", cfg, "--seeds", "0", "--generations", 2, "--out",
              tmp_path / "s", check=False)  # a sweep extends through evolve, which refuses
    assert out.returncode == 1 and "nevergrad's optimizers fix their budget" in out.stderr
    assert "generations = 1" in next((tmp_path / "s").glob("*-seed0/config.toml")).read_text()


def test_sweep_takes_the_run_flags(tmp_path):
    cfg = config(tmp_path, 5)
    out = cli("sweep", "--config", cfg, "--seeds", "0", "--generations", 1, "--population", 12,
              "--out", tmp_path / "s", "--quiet")
    assert out.returncode == 0
    run = aquaevo.load_run(next((tmp_path / "s").glob("*-seed0")))
    assert run.settings.run.generations == 1 and run.settings.ga.population == 12
    out = cli("sweep", "--config", cfg, "--seeds", "0", "--generations", 1, "--population", 10,
              "--out", tmp_path / "s", check=False)
    assert out.returncode == 1 and "ga.population: run has 12, asked 10" in out.stderr


def test_help_names_what_the_registries_hold():
    from aquaevo.creature import KINDS
    from aquaevo.experiment.settings import Settings
    from aquaevo.optim.base import KINDS as OPTIMIZERS

    text = " ".join(cli("evolve", "--help").stdout.split())
    for name in [f.name for f in fields(Settings)] + [k for k in KINDS if k != "mjcf"]:
        assert name in text, name
    assert ", ".join(OPTIMIZERS) in text.replace("map- elites", "map-elites")
    from aquaevo.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        assert parser.description, name


def test_vector_flags_take_negative_numbers(tmp_path):
    aquaevo.evolve(config(tmp_path, 1), out=tmp_path / "r")
    moved = json.loads(cli("analyze", tmp_path / "r", "--json", "--light", "-1.5,5,-.5").stdout)
    assert moved["light"] == [-1.5, 5.0, -0.5]
    out = cli("analyze", tmp_path / "r", "--cell", "-1,0", check=False)
    assert out.returncode == 2 and "expected I,J (two whole numbers >= 0" in out.stderr


def test_outputs_say_lower_is_better_with_the_unit_and_count_right(tmp_path):
    out = cli("evolve", "--config", config(tmp_path, 1), "--out", tmp_path / "r")
    assert "finished 1 generation (" in out.stdout and "lower is better" in out.stdout
    assert "fitness best" in out.stdout and " m (lower is better)" in out.stdout
    text = cli("analyze", tmp_path / "r").stdout
    assert "lower is better" in text and "eq. (4)" in text
    from aquaevo.tools.gait import creature_checks
    from aquaevo.tools.validate import format_table

    run = aquaevo.load_run(tmp_path / "r")
    table = format_table(creature_checks(run.elite[None], run.settings.episode, per_genome=True))
    assert "rel_error: |measured - expected| / |expected|" in table
    assert "_joint_speed_over_command: the" in " ".join(table.split())


def test_ctrl_c_is_one_line_and_leaves_nothing_half_written(tmp_path):
    cfg = config(tmp_path, 1)  # an episode of 30 s: its video takes seconds to render
    cfg.write_text(cfg.read_text().replace("steps = 40", "steps = 1800"))
    aquaevo.evolve(cfg, out=tmp_path / "r")
    proc = subprocess.Popen([sys.executable, "-m", "aquaevo.cli", "replay", str(tmp_path / "r"),
                             "--video", "--out", str(tmp_path / "v")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            # (a test runner's worker may ignore SIGINT, which a child inherits)
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not (tmp_path / "v" / "replay.html").exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:  # (the video finished first: nothing to interrupt)
        pytest.skip("the command finished before the interrupt")
    assert proc.returncode == 130, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err and lines[-1].startswith("aquaevo replay: interrupted; ")
    assert not [p for p in (tmp_path / "v").iterdir() if "tmp" in p.name]
