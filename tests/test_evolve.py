"""`aquaevo evolve`: the run directory, determinism, resume after kill -9, bad input."""

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from aquaevo.creature import FlatfishDesign
from aquaevo.experiment.checkpoint import CHECKPOINT, PREVIOUS
from aquaevo.experiment.rundir import HEADER, read_history
from aquaevo.measure.convergence import convergence_warning, timestep_convergence
from aquaevo.physics import PhysicsSettings
from aquaevo.task import EpisodeSettings, TaskSettings
from aquaevo.tools.gait import random_genomes

from conftest import SMALL_RUN, history_columns

SMALL = SMALL_RUN


def small_config(tmp_path, steps=30, generations=6, extra=""):
    path = tmp_path / f"small-{steps}-{generations}.toml"
    path.write_text(SMALL.format(steps=steps, generations=generations) + extra)
    return path


def aquaevo(*args, check=True, **kw):
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                         capture_output=True, text=True, **kw)
    if check and out.returncode != 0:
        raise AssertionError(out.stderr + out.stdout)
    return out


columns = history_columns


def test_run_directory_contract(tmp_path):
    cfg = small_config(tmp_path)
    out = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "r", "--threads", 1)
    run = tmp_path / "r"
    for name in ("config.toml", "history.csv", "elite.npz", "checkpoint.npz", "run.log"):
        assert (run / name).exists(), name
    lines = (run / "history.csv").read_text().splitlines()
    assert lines[0] == HEADER and len(lines) == 1 + 6
    h = read_history(run)
    assert h[:, 0].tolist() == list(range(6))
    # evaluations: all 8 at first, then the 2 elites' fitness is reused: 6 new a generation
    assert h[:, 6].tolist() == [8 + 6 * g for g in range(6)]
    assert np.all(np.diff(h[:, 1]) <= 0)  # elitism: the best never gets worse
    assert np.all(h[:, 1] <= h[:, 2]) and np.all(h[:, 2] <= h[:, 3])
    with np.load(run / "elite.npz") as z:
        assert z["fitness"] == h[:, 1].min() and z["genome"].shape == (2033,)
        assert 0 <= int(z["generation"]) < 6
    config = (run / "config.toml").read_text()
    assert "[versions]" in config and "mujoco = " in config and "population = 8" in config
    # plain progress lines when not on a terminal
    assert "generation 6/6" in out.stdout and "remaining" in out.stdout
    assert f"results: {run}" in out.stdout
    # the elite's timestep convergence, checked at the end of the run
    assert "elite at dt/2: " in out.stdout and "at dt/4: " in out.stdout
    assert "elite at dt/2: " in (run / "run.log").read_text()
    record = json.loads((run / "convergence.json").read_text())
    assert record["elite"]["passed"] and record["replaced"] is None
    assert record["elite"]["fitness"] == h[:, 1].min()
    # a run killed after its last generation, before this check, makes it when resumed
    (run / "convergence.json").unlink()
    aquaevo("evolve", "--resume", run, "--quiet")
    assert json.loads((run / "convergence.json").read_text()) == record


def test_an_unconverged_elite_gets_one_warning_line(tmp_path):
    """A genome that diverges at dt but not at dt/2 fails the criterion, with one warning line."""
    settings = EpisodeSettings(task=TaskSettings(steps=120),
                               physics=PhysicsSettings(substeps=1, integrator="implicitfast"),
                               creature=FlatfishDesign(motor_time_constant=0.002))
    genome = random_genomes(settings, 2, seed=0)[1]
    result = timestep_convergence(genome, settings)
    assert result["fitness"] == math.inf and math.isfinite(result["fitness_half_dt"])
    assert not result["passed"]
    warning = convergence_warning(result)
    assert warning.startswith("warning:") and "\n" not in warning and "diverged" in warning
    # a creature that holds still (every R output at its floor) scores the same at any step
    settings = EpisodeSettings(task=TaskSettings(steps=120))
    still = np.zeros(settings.layout.size)
    parts = settings.layout.unpack(still)
    parts["W1"][26, :] = 5.0  # a constant input (cos of the right eye's angle) ...
    parts["W2"][:, 0::2] = -1.0  # ... drives every R output to -1: R = 0
    result = timestep_convergence(still, settings)
    assert result["passed"] and result["change_quarter_dt"] < 1e-6
    assert convergence_warning(result) is None


def test_a_run_without_a_converged_elite_warns_on_one_line_and_exits_0(tmp_path):
    """RK4 (explicit) with a 10 us servo at one step per control step: every genome diverges.
    The run warns before it starts that the servos are beyond RK4's stability, finishes with
    status 0 and one warning line about convergence, each on stderr and in run.log."""
    cfg = small_config(tmp_path, generations=2, extra=(
        '[physics]\nsubsteps = 1\nintegrator = "rk4"\n[creature]\n'
        "motor_time_constant = 0.00001\n"))
    out = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "r", "--quiet")
    warnings = [line for line in out.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 2
    assert "servos' fastest coupled mode" in warnings[0]
    assert "timestep convergence" in warnings[1]
    log = (tmp_path / "r" / "run.log").read_text()
    assert warnings[0] in log and warnings[1] in log


def test_same_seed_same_history_across_reruns_and_threads(tmp_path):
    cfg = small_config(tmp_path)
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "a", "--threads", 1, "--quiet")
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "b", "--threads", 2, "--quiet")
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "c", "--seed", 1, "--quiet")
    assert np.array_equal(columns(tmp_path / "a"), columns(tmp_path / "b"))
    assert not np.array_equal(columns(tmp_path / "a"), columns(tmp_path / "c"))


@pytest.mark.parametrize("lights", [
    "", "[task]\nn_lights = 2\nresample_lights = true\n",
    '[optimizer]\nkind = "sep-cmaes"\n[cmaes]\npopulation = 8\nrestarts = 1\n[task]\n',
    '[optimizer]\nkind = "nevergrad"\n[nevergrad]\npopulation = 8\n[task]\n',
    # full CMA-ES: its 66 MB state is checkpointed every 9th generation only
    '[optimizer]\nkind = "cmaes"\n[cmaes]\npopulation = 8\n[task]\n'],
    ids=["one_light", "resampled_lights", "sep_cmaes", "nevergrad_de", "full_cmaes"])
def test_resume_after_kill_9_at_random_moments_equals_an_uninterrupted_run(tmp_path, lights):
    # the other optimizers' cases are shorter (their generations cost more bookkeeping)
    cfg = small_config(tmp_path, steps=120, generations=40 if "optimizer" in lights else 120)
    if lights:  # the lights' own random stream, drawn anew every generation, survives kill -9;
        # so does every optimizer's state
        cfg.write_text(cfg.read_text().replace("[task]\n", lights))
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "ref", "--quiet")
    run = tmp_path / "run"
    rng = np.random.default_rng(0)
    kills = 0
    args = ["evolve", "--config", cfg, "--out", run, "--quiet"]

    def rows():
        try:
            return len((run / "history.csv").read_text().splitlines())
        except FileNotFoundError:
            return 0

    for _ in range(6):
        before = rows()
        proc = subprocess.Popen([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.time() + 120
        while proc.poll() is None and rows() <= before + 1 and time.time() < deadline:
            time.sleep(0.02)  # wait until this process has made progress
        time.sleep(rng.uniform(0.0, 0.4))  # then kill it at a random moment
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait()
        if proc.returncode == 0:
            break
        args = ["evolve", "--resume", run, "--quiet"]
    else:
        aquaevo("evolve", "--resume", run, "--quiet")
    assert kills >= 1
    assert np.array_equal(columns(run), columns(tmp_path / "ref"))
    again = aquaevo("evolve", "--resume", run)
    assert "already finished" in again.stdout and again.returncode == 0


def test_resume_survives_crashes_inside_a_checkpoint_write(tmp_path):
    cfg = small_config(tmp_path, generations=8)
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "ref", "--quiet")
    partial = tmp_path / "partial"
    aquaevo("evolve", "--config", small_config(tmp_path, generations=8), "--out", partial,
            "--quiet")
    # make it look as if it had been killed in generation 5's checkpoint write, after generation
    # 5's history row was written: checkpoint.npz renamed away, a half-written tmp file left
    shutil.copy(partial / PREVIOUS, partial / CHECKPOINT)  # generation 7 done -> 6 done
    os.replace(partial / CHECKPOINT, partial / PREVIOUS)
    (partial / (CHECKPOINT + ".tmp")).write_bytes(b"PK\x03\x04 half a zip")
    with open(partial / "history.csv", "a") as f:
        f.write("8,123.0,12")  # a torn line past the checkpoint
    aquaevo("evolve", "--resume", partial, "--quiet")
    assert np.array_equal(columns(partial), columns(tmp_path / "ref"))
    assert "resuming from checkpoint.prev.npz" in (partial / "run.log").read_text()


def test_corrupted_checkpoints_are_reported_not_raised(tmp_path):
    cfg = small_config(tmp_path, generations=3)
    run = tmp_path / "r"
    aquaevo("evolve", "--config", cfg, "--out", run, "--quiet")
    (run / CHECKPOINT).write_bytes(b"garbage")
    (run / PREVIOUS).write_bytes(b"more garbage")
    out = aquaevo("evolve", "--resume", run, check=False)
    assert out.returncode == 2
    assert "is corrupted" in out.stderr and "Traceback" not in out.stderr
    assert "history.csv" in out.stderr


def test_out_directory_with_a_run_is_refused_unless_force_and_settings_must_match(tmp_path):
    cfg = small_config(tmp_path, generations=2)
    run = tmp_path / "r"
    aquaevo("evolve", "--config", cfg, "--out", run, "--quiet")
    out = aquaevo("evolve", "--config", cfg, "--out", run, check=False)
    assert out.returncode == 2 and "already holds a run" in out.stderr and "--force" in out.stderr
    aquaevo("evolve", "--config", cfg, "--out", run, "--force", "--seed", 3, "--quiet")
    assert "seed = 3" in (run / "config.toml").read_text()
    out = aquaevo("evolve", "--resume", run, "--population", 10, check=False)
    assert out.returncode == 2 and "other settings" in out.stderr
    assert "ga.population: run has 8, asked 10" in out.stderr
    out = aquaevo("evolve", "--resume", tmp_path / "nothing", check=False)
    assert out.returncode == 2 and "holds no run" in out.stderr


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("[ga]\nmutation_rat = 0.1\n", "unknown config key ga.mutation_rat"),
        ("[physiks]\nsubsteps = 4\n", r"unknown config section \[physiks\]"),
        ('[physics]\nsubsteps = "eight"\n', "physics.substeps must be an integer"),
        ("[task]\nstart = [0, 5]\n", "task.start must be three finite numbers"),
        ("[water]\ndensity = -3.0\n", "water.density must be a finite number >= 0"),
        ("[run]\nseed = 1.5\n", "run.seed must be an integer"),
        ("[run]\nconverged_candidates = -1\n", "run.converged_candidates must be an integer >= 0"),
        ("[map_elites]\nscreen_half_dt = 1\n", "map_elites.screen_half_dt must be true or false"),
        ("[ga]\ncrossover_rate = 2\n", "ga.crossover_rate must be a probability in"),
        ("not toml at all [", "is not valid TOML"),
        ('[optimizer]\nkind = "pso"\n', "optimizer.kind must be one of ga, cmaes, sep-cmaes, "
                                         "nevergrad, map-elites, got 'pso'"),
        ('[optimizer]\nkind = "nevergrad"\n[nevergrad]\noptimizer = "TwoPointDE"\n',
         "nevergrad.optimizer 'TwoPointDE' is not in nevergrad's registry; did you mean "
         "TwoPointsDE"),
        ('[optimizer]\nkind = "nevergrad"\n[nevergrad]\noptimizer = "BO"\n',
         "'BO' is sequential .*: nevergrad.population must be 1, got 30"),
        ("[cmaes]\npopulation = 1\n", "cmaes.population must be an integer >= 2"),
        ("[cmaes]\nsigma0 = -0.1\n", "cmaes.sigma0 must be a finite number > 0"),
        ('[optimizer]\nkind = "cmaes"\n[creature]\nkind = "eel"\n',
         "this genome has 4563 genes, more than its limit of 2500: use kind = \"sep-cmaes\""),
    ],
)
def test_bad_config_gets_one_clear_error(tmp_path, extra, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(extra)
    out = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "r", check=False)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    import re

    assert re.search(message, out.stderr), out.stderr
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--population", "6"], r"ga.population \(6\) must be at least ga.elite \+ ga.random"),
        (["--steps", "0"], "expected a whole number >= 1"),
        (["--optimizer", "cma"], "argument --optimizer: invalid choice: 'cma'"),
        (["--optimizer", "cmaes", "--population", "1"], "cmaes.population must be an integer"),
        (["--threads", "-2"], "expected a whole number >= 1"),
    ],
)
def test_impossible_flags_are_refused(tmp_path, flags, message):
    import re

    out = aquaevo("evolve", "--out", tmp_path / "r", *flags, check=False)
    assert out.returncode == 2 and re.search(message, out.stderr), out.stderr


def test_population_flag_sets_the_chosen_optimizers_and_every_creature_runs_with_cma(tmp_path):
    """--population goes to the chosen kind's section; sep-CMA-ES with an eel on two fixed lights:
    each generation is P genomes and the motionless reference on 2 lights (CMA never repeats a
    genome, so nothing is reused)."""
    cfg = tmp_path / "eel.toml"
    cfg.write_text('[creature]\nkind = "eel"\n[task]\nsteps = 20\nn_lights = 2\n'
                   "[run]\ngenerations = 3\n")
    run = tmp_path / "r"
    out = aquaevo("evolve", "--config", cfg, "--optimizer", "sep-cmaes", "--population", 5,
                  "--out", run)
    config = (run / "config.toml").read_text()
    assert 'kind = "sep-cmaes"' in config and "[cmaes]\nsigma0 = 0.5\npopulation = 5" in config
    assert "population = 20" in config  # [ga] untouched
    h = read_history(run)
    assert h[:, 6].tolist() == [2 * 6 * (g + 1) for g in range(3)]
    assert "sep-cmaes: generation 3/3  evaluations 36" in out.stdout  # the progress names both
    assert "(36 evaluations)" in out.stdout


def test_a_checkpoint_from_before_the_evaluations_column_is_refused_in_one_line(tmp_path):
    import json

    cfg = small_config(tmp_path, generations=2)
    run = tmp_path / "r"
    aquaevo("evolve", "--config", cfg, "--out", run, "--quiet")
    cfg.write_text(cfg.read_text().replace("generations = 2", "generations = 4"))
    text = (run / "config.toml").read_text().replace("generations = 2", "generations = 4")
    (run / "config.toml").write_text(text)
    with np.load(run / CHECKPOINT) as z:  # the format of the runs before
        meta = json.loads(str(z["meta"]))
        old = {"population": z["opt.population"], "best_genome": z["opt.best_genome"],
               "history": z["history"][:, :6],
               "meta": np.array(json.dumps({"ga": meta["state"], "elapsed": 1.0,
                                            "format": 1}))}
    for name in (CHECKPOINT, PREVIOUS):
        np.savez(run / name, **old)
    out = aquaevo("evolve", "--resume", run, check=False)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "checkpoint format 1" in out.stderr and "cannot be resumed" in out.stderr
    assert read_history(run).shape == (2, 7)  # nothing lost; the report still reads the run


def test_an_elite_that_fails_the_convergence_check_gives_way_to_the_best_that_passes(tmp_path):
    """The end-of-run check: the fish at one step per control step (implicitfast), whose best
    random genome of this draw changes by more than 3 % at dt/2. The elite becomes the best of
    the last generation that passes (checked here one by one, independently), elite.npz and
    convergence.json say so, and the replaced genome is kept; with converged_candidates = 0 the
    elite stays, with the warning."""
    from aquaevo.creature.fish import FishDesign
    from aquaevo.evaluate import Evaluator
    from aquaevo.experiment.run import final_elite
    from aquaevo.experiment.rundir import RunLog
    from aquaevo.experiment.settings import RunOptions, Settings
    from aquaevo.optim.ga import GA, GASettings

    def run(limit, where):
        settings = Settings(creature=FishDesign(substeps=1), task=TaskSettings(steps=900),
                            physics=PhysicsSettings(integrator="implicitfast", substeps=1),
                            run=RunOptions(generations=1, converged_candidates=limit))
        genomes = random_genomes(settings.episode, 24, seed=0)
        opt = GA(settings.episode.genome_size, GASettings(population=24, elite=2, parents=2,
                                                           random=2),
                 sampler=lambda rng, count, n: genomes[:count])
        evaluator = Evaluator(settings.episode)
        fitness = evaluator.evaluate(opt.ask()).fitness
        opt.tell(fitness)
        where.mkdir()
        conv, warning, _ = final_elite(settings, where, RunLog(where / "run.log"), opt, evaluator,
                                    None)
        return settings, genomes, fitness, opt, conv, warning

    settings, genomes, fitness, opt, conv, warning = run(16, tmp_path / "a")
    order = np.argsort(fitness, kind="stable")
    checks = [timestep_convergence(genomes[i], settings.episode) for i in order]
    assert not checks[0]["passed"]  # the draw's best fails (else this test tests nothing)
    first = next(k for k, c in enumerate(checks) if c["passed"])
    best = order[first]
    assert conv == checks[first] and warning is None
    with np.load(tmp_path / "a" / "elite.npz") as z:
        assert np.array_equal(z["genome"], genomes[best]) and z["fitness"] == fitness[best]
    record = json.loads((tmp_path / "a" / "convergence.json").read_text())
    assert record["candidates_checked"] == first and record["elite"]["passed"]
    assert record["replaced"]["fitness"] == fitness[order[0]]
    assert record["replaced"]["genome"] == genomes[order[0]].tolist()
    assert "the elite is now candidate" in (tmp_path / "a" / "run.log").read_text()
    # off: the elite stays, with the one warning line
    _, _, _, opt, conv, warning = run(0, tmp_path / "b")
    assert conv == checks[0] and warning.startswith("warning: the elite is not converged")
    assert not (tmp_path / "b" / "elite.npz").exists()  # (the loop writes it; it is untouched)
    record = json.loads((tmp_path / "b" / "convergence.json").read_text())
    assert record["replaced"] is None and not record["elite"]["passed"]
