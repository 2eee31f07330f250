"""The light per simulation (multi-light tasks): a mocap body whose position each simulation holds,
so that one batch evaluates a population on several lights, bit-identically to worlds built with
each light, and the default (one fixed light) unchanged."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.creature import EelDesign
from aquaevo.evaluate import Evaluator, evaluate_serial, light_mocap, record
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.tools.gait import random_genomes

LIGHTS = np.array([[5.5, 5.0, 0.0], [-2.0, 6.0, 1.5], [0.5, 4.0, -3.0]])


@pytest.mark.parametrize("creature", [None, EelDesign()], ids=["flatfish", "eel"])
def test_a_batch_of_population_x_lights_equals_one_world_per_light(creature):
    settings = EpisodeSettings(task=TaskSettings(steps=120))
    if creature is not None:
        settings = replace(settings, creature=creature)
    genomes = random_genomes(settings, 3, seed=2)
    fitness, diverged = Evaluator(settings, threads=2).evaluate_lights(genomes, LIGHTS)
    assert fitness.shape == (3, 3) and not diverged.any()
    for k, light in enumerate(LIGHTS):
        moved = replace(settings, task=replace(settings.task, light=tuple(light)))
        one = Evaluator(moved, threads=1).evaluate(genomes, reuse=False).fitness
        assert fitness[:, k].tolist() == one.tolist()  # bit for bit
        world = build_world(settings)  # the run's world, the light set in its state
        assert record(genomes[0], world=world, light=light).fitness == fitness[0, k]
    assert len(set(fitness[0].tolist())) == 3  # the lights matter


def test_the_default_light_is_the_task_light_and_the_mocap_body_feels_no_water():
    settings = EpisodeSettings(task=TaskSettings(steps=60))
    world = build_world(settings)
    model = world.model
    data = mujoco.MjData(model)
    np.testing.assert_array_equal(data.mocap_pos[light_mocap(model)], settings.task.light)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "light")
    assert model.body_geomnum[body] == 0  # only a site: nothing for the water to act on
    genome = random_genomes(settings, 1, seed=4)
    plain = Evaluator(settings).evaluate(genome, reuse=False).fitness[0]
    assert plain == evaluate_serial(genome[0], world)
    assert Evaluator(settings).evaluate_lights(genome, [settings.task.light])[0][0, 0] == plain


def test_bad_lights_are_refused():
    ev = Evaluator(EpisodeSettings(task=TaskSettings(steps=10)))
    genome = random_genomes(ev.settings, 1)
    with pytest.raises(ValueError, match=r"lights must be a \(K, 3\) array"):
        ev.evaluate_lights(genome, [[1.0, 2.0]])
    with pytest.raises(ValueError, match="finite"):
        ev.evaluate_lights(genome, [[np.nan, 2.0, 0.0]])


def test_the_plugin_refuses_a_light_body_that_is_not_mocap():
    from aquaevo.task.world import build_spec

    spec = build_spec(EpisodeSettings())
    plugin = next(p for p in spec.plugins if p.name == "brain")
    plugin.config = {**plugin.config, "light_body": "seg0"}
    with pytest.raises(Exception, match="config key 'light_body' must name a mocap body"):
        spec.compile()


def test_the_held_out_light_distribution():
    from aquaevo.task.lights import LightDistribution

    start = np.array([0.0, 5.0, 0.0])
    lights = LightDistribution().sample(np.random.default_rng(0), 4000, start)
    v = lights - start
    d = np.linalg.norm(v, axis=1)
    elevation = np.degrees(np.arcsin(v[:, 1] / d))
    azimuth = np.degrees(np.arctan2(v[:, 2], v[:, 0])) % 360
    assert d.min() >= 2.0 and d.max() <= 4.0 and abs(d.mean() - 3.0) < 0.05
    assert np.abs(elevation).max() <= 30.0 + 1e-9
    assert abs(np.abs(elevation).mean() - 15.0) < 0.5  # uniform in angle
    counts = np.histogram(azimuth, bins=8, range=(0, 360))[0]
    assert counts.min() > 400  # the full circle, behind the creature included
    with pytest.raises(ValueError, match="light distances must be 0 < lo <= hi"):
        LightDistribution(distance_m=(3.0, 2.0))


def test_phototaxis_command_json(tmp_path):
    import json
    import subprocess
    import sys

    from aquaevo.experiment.rundir import load_elite, saved_settings
    from aquaevo.measure.analysis import analyze
    from aquaevo.measure.phototaxis import light_distances

    from conftest import small_run_config

    def aquaevo(*args):
        out = subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return out.stdout

    (tmp_path / "c.toml").write_text(small_run_config(steps=120, generations=2))
    run = tmp_path / "run"
    aquaevo("evolve", "--config", tmp_path / "c.toml", "--seed", 3, "--out", run, "--quiet")
    doc = json.loads(aquaevo("phototaxis", run, "--n-lights", 4, "--json"))
    assert set(doc) == {"seed", "n_lights", "success_rate", "median_closest_m", "lights"}
    assert doc["seed"] == 2**32 + 3 and doc["n_lights"] == 4 and len(doc["lights"]) == 4
    assert doc["success_rate"] == sum(r["reached"] for r in doc["lights"]) / 4
    assert doc["median_closest_m"] == pytest.approx(np.median([r["closest_m"]
                                                              for r in doc["lights"]]))
    for r in doc["lights"]:
        assert set(r) == {"position", "closest_m", "final_m", "reached"}
        assert 2.0 <= np.linalg.norm(np.array(r["position"]) - [0, 5, 0]) <= 4.0
        assert r["reached"] == (r["closest_m"] <= 0.5)
    again = json.loads(aquaevo("phototaxis", run, "--n-lights", 4, "--json"))
    assert again == doc
    other = json.loads(aquaevo("phototaxis", run, "--n-lights", 4, "--seed", 7, "--json"))
    assert other["seed"] == 7 and other["lights"][0]["position"] != doc["lights"][0]["position"]
    # distances are measured as `aquaevo analyze` measures them
    settings = saved_settings(run).episode
    genome, _ = load_elite(run, settings.layout.size)
    (same,) = light_distances(genome, settings, [settings.task.light])
    a = analyze(genome, settings)
    assert same["closest_m"] == a["min_distance_m"] and same["final_m"] == a["final_distance_m"]


def _small(**task):
    from aquaevo.experiment.settings import Settings, replace_settings

    return replace_settings(Settings(), ga={"population": 8, "elite": 2, "parents": 2,
                                           "random": 2},
                            task={"steps": 90, **task}, run={"generations": 3, "seed": 5})


def test_multi_light_fitness_is_the_mean_over_lights_of_eq4_over_the_motionless():
    from aquaevo.measure.analysis import motionless_fitness
    from aquaevo.task.lights import motionless_genome

    settings = EpisodeSettings(task=TaskSettings(steps=90))
    genomes = random_genomes(settings, 3, seed=8)
    ev = Evaluator(settings, threads=2)
    f, _ = ev.evaluate_lights(genomes, LIGHTS)
    still = []
    for light in LIGHTS:
        moved = replace(settings, task=replace(settings.task, light=tuple(light)))
        still.append(motionless_fitness(moved))
    # the motionless genome is bit for bit the motionless creature
    m, _ = ev.evaluate_lights(motionless_genome(settings.layout)[None], LIGHTS)
    assert m[0].tolist() == still
    multi = ev.evaluate_multi(genomes, LIGHTS, reuse=False).fitness
    np.testing.assert_array_equal(multi, np.mean(f / np.array(still)[None], axis=1))
    # one light: eq. (4) itself
    one = ev.evaluate_multi(genomes, LIGHTS[1:2], reuse=False).fitness
    assert one.tolist() == f[:, 1].tolist()
    again = ev.evaluate_multi(genomes, LIGHTS[1:2])
    assert again.reused.all() and again.fitness.tolist() == one.tolist()


def test_a_resampled_multi_light_run_resumes_identically(tmp_path):
    from aquaevo.experiment.checkpoint import load_checkpoint
    from aquaevo.experiment.run import evolve

    settings = _small(n_lights=3, resample_lights=True)
    evolve(settings, tmp_path / "whole", threads=2, progress=False)
    from aquaevo.experiment.settings import replace_settings

    evolve(replace_settings(settings, run={"generations": 2}), tmp_path / "part", threads=1,
           progress=False)
    cfg = tmp_path / "part" / "config.toml"
    cfg.write_text(cfg.read_text().replace("generations = 2", "generations = 3"))
    evolve(None, tmp_path / "part", resume=True, threads=2, progress=False)

    def rows(run):  # all but elapsed_s
        return [r.split(",")[:5] + r.split(",")[6:] for r in
                (tmp_path / run / "history.csv").read_text().splitlines()]

    assert rows("part") == rows("whole")
    # evaluations: resampled lights reuse nothing; each generation is P genomes and the
    # motionless reference, on 3 lights each
    p = settings.ga.population
    assert [int(r[-1]) for r in rows("whole")[1:]] == [3 * (p + 1) * (g + 1) for g in range(3)]
    ck = load_checkpoint(tmp_path / "whole" / "checkpoint.npz")
    assert len(ck.lights["current"]) == 3
    # the lights are drawn anew each generation, from the distribution, off the run's seed
    from aquaevo.task.lights import TrainingLights

    tl = TrainingLights(settings.task, 5)
    first, second = tl.for_generation().copy(), tl.for_generation().copy()
    assert not np.array_equal(first, second)
    d = np.linalg.norm(first - np.array(settings.task.start), axis=1)
    assert np.all((d >= 2.0) & (d <= 4.0))
    # the GA's stream is untouched: the same first population with one light or many
    from aquaevo.optim.factory import make_optimizer

    def make_ga(s):
        layout = s.episode.layout
        return make_optimizer("ga", s.ga, size=layout.size, phases=layout.n_act, seed=s.run.seed,
                              generations=s.run.generations)

    np.testing.assert_array_equal(make_ga(settings).ask(), make_ga(_small()).ask())
    # fixed lights stay the same
    tl = TrainingLights(_small(n_lights=3).task, 5)
    assert np.array_equal(tl.for_generation().copy(), tl.for_generation())


@pytest.mark.parametrize("task, message", [
    ({"light_distance_m": [-1.0, 2.0]}, "task.light_distance_m must be \\[lo, hi\\] with 0 < lo"),
    ({"light_distance_m": [3.0, 2.0]}, "task.light_distance_m must be \\[lo, hi\\]"),
    ({"lights": []}, "task.lights must list at least one light"),
    ({"lights": [[3.0, 5.0, 0.0]], "n_lights": 2}, "task.lights and task.n_lights exclude"),
    ({"lights": [[3.0, -0.5, 0.0]]}, "task.lights\\[0\\] = \\[3.0, -0.5, 0.0\\] is at or below"),
    ({"lights": [[0.2, 5.0, 0.0]]}, "task.lights\\[0\\] = \\[0.2, 5.0, 0.0\\] is inside the "
                                    "creature"),
    ({"n_lights": 4, "light_distance_m": [2.0, 40.0]}, "at or below the bottom"),
    ({"n_lights": -1}, "task.n_lights must be an integer in \\[0, 1024\\]"),
    ({"n_lights": 2, "light_distance_m": [0.5, 3.0]}, "puts lights inside the creature"),
])
def test_bad_light_settings_name_the_key(task, message, tmp_path):
    import tomli_w

    from aquaevo.experiment.settings import load_settings

    path = tmp_path / "c.toml"
    path.write_text(tomli_w.dumps({"task": task}))
    with pytest.raises(ValueError, match=message):
        load_settings(path)


def test_phototaxis_draws_from_the_runs_distribution():
    from aquaevo.measure.phototaxis import phototaxis

    settings = EpisodeSettings(task=TaskSettings(steps=30, light_distance_m=(1.5, 1.6)))
    genome = random_genomes(settings, 1)[0]
    doc = phototaxis(genome, settings, run_seed=0, n_lights=5)
    for r in doc["lights"]:
        assert 1.5 <= np.linalg.norm(np.array(r["position"]) - [0, 5, 0]) <= 1.6


def test_the_shipped_phototaxis_recipe_keeps_the_issues_task():
    """examples/phototaxis.toml: a built-in creature on many lights from the task's default
    distribution ([2, 4] m, +-30 deg, any azimuth) with the 900-step episode; its brain and
    optimizer are its own. A generation of its population on two of its lights runs finite."""
    from pathlib import Path

    from aquaevo.creature import BUILT_IN
    from aquaevo.experiment.settings import Settings, load_settings
    from aquaevo.task.lights import TrainingLights

    path = Path(__file__).resolve().parents[1] / "examples" / "phototaxis.toml"
    s = load_settings(path)
    task, default = s.episode.task, Settings().episode.task
    assert s.episode.creature.kind in BUILT_IN
    assert task.n_lights > 0 and task.lights is None
    assert (task.light_distance_m, task.light_elevation_deg, task.steps) == \
        (default.light_distance_m, default.light_elevation_deg, default.steps) == \
        ((2.0, 4.0), 30.0, 900)
    short = replace(s.episode, task=replace(task, steps=30))
    lights = TrainingLights(task, seed=0).for_generation()
    assert lights.shape == (task.n_lights, 3)
    genomes = random_genomes(short, 3, seed=1)
    f = Evaluator(short, threads=2).evaluate_multi(genomes, lights[:2], reuse=False).fitness
    assert np.all(np.isfinite(f)) and np.all(f > 0)


@pytest.mark.parametrize("optimizer", [
    {"kind": "ga"}, {"kind": "cmaes"}, {"kind": "sep-cmaes"}, {"kind": "nevergrad"}],
    ids=lambda o: o["kind"])
def test_every_optimizer_trains_on_resampled_lights(tmp_path, optimizer):
    """Each optimizer on 2 lights drawn anew every generation: a finite history of multi-light
    fitness (the mean of eq. (4) over the motionless; a random genome scores near 1), each
    generation's evaluations P (+1 motionless) x 2, and the same history again."""
    from aquaevo.experiment.run import evolve
    from aquaevo.experiment.settings import replace_settings

    section = {"sep-cmaes": "cmaes"}.get(optimizer["kind"], optimizer["kind"])
    extra = {} if section == "ga" else {section: {"population": 6}}
    settings = replace_settings(_small(n_lights=2, resample_lights=True, steps=30),
                                optimizer=optimizer, **extra)
    for name in ("a", "b"):
        evolve(settings, tmp_path / name, threads=2, progress=False)
    a = (tmp_path / "a" / "history.csv").read_text().splitlines()
    b = (tmp_path / "b" / "history.csv").read_text().splitlines()
    rows = [r.split(",") for r in a[1:]]
    assert len(rows) == 3 and [r[:5] for r in rows] == [r.split(",")[:5] for r in b[1:]]
    best = np.array([float(r[1]) for r in rows])
    assert np.all(np.isfinite(best)) and np.all((best > 0.5) & (best < 1.5))
    population = 8 if section == "ga" else 6
    assert [int(r[-1]) for r in rows] == [2 * (population + 1) * (g + 1) for g in range(3)]
