"""Bodies that evolve with their brains ([morphology] evolve = true): the joint genome, the
evaluation of a population of different bodies (each on its own model, equal to its serial
episode, deterministic across threads), refused bodies, and a short run through the CLI that
resumes, replays and analyses its elite's own body."""

import json
import subprocess
import sys
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.brain.config import BrainConfig
from aquaevo.creature import ChainDesign
from aquaevo.creature.morphology import MorphologySettings
from aquaevo.evaluate import evaluate_serial
from aquaevo.evaluate.bodies import BodyEvaluator
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.water import WaterConfig, reference_wrenches

SETTINGS = EpisodeSettings(creature=ChainDesign(), brain=BrainConfig(hidden=4, biases=True),
                           task=TaskSettings(steps=60), morphology=MorphologySettings(True))


def genomes(n, seed=0, settings=SETTINGS):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, settings.genome_size)) * 0.5


def test_the_joint_genome_is_the_body_then_the_brain():
    s = SETTINGS
    assert s.body_genes == 50 and s.genome_size == 50 + s.layout.size
    g = genomes(1)[0]
    episode, brain = s.body_of(g)
    assert not episode.morphology.evolve and episode.creature.padded_brain
    assert np.array_equal(brain, g[50:]) and episode.layout == s.layout
    with pytest.raises(ValueError, match="an episode whose body evolves has a world per genome"):
        build_world(s)
    with pytest.raises(ValueError, match='morphology.evolve = true needs \\[creature\\] kind = '
                                         '"chain"'):
        EpisodeSettings(morphology=MorphologySettings(True))
    with pytest.raises(ValueError, match="a genome must be a flat vector of"):
        s.body_of(g[:-1])


def test_a_population_of_bodies_equals_each_bodys_serial_episode_on_any_thread_count():
    pop = genomes(6, seed=1)
    pop[3] = pop[1]  # a clone: one compiled world serves both
    one = BodyEvaluator(SETTINGS, threads=1)
    f1 = one.evaluate(pop, reuse=False).fitness
    two = BodyEvaluator(SETTINGS, threads=2)
    f2 = two.evaluate(pop, reuse=False).fitness
    assert f1.tobytes() == f2.tobytes() and np.all(np.isfinite(f1))
    assert two.compiled == 5 and two.refused == 0
    for g, f in zip(pop, f1, strict=True):
        episode, brain = SETTINGS.body_of(g)
        assert evaluate_serial(brain, build_world(episode)) == f
    assert len({SETTINGS.body_of(g)[0].creature.length for g in pop}) == 5  # different bodies


def test_bodies_of_one_layout_feel_their_own_water():
    """Two bodies with the same layout (segments, fins) but other sizes: each world's water
    plugin holds its own geometry, its passive force at the same motion the twin's of that body."""
    rng = np.random.default_rng(4)
    worlds, keys = [], []
    from aquaevo.creature.morphology import body_genome

    codec = body_genome(SETTINGS.creature)
    while len(worlds) < 2:
        g = rng.normal(size=SETTINGS.genome_size)
        episode, _ = SETTINGS.body_of(g)
        key = codec.layout_key(episode.creature)
        if worlds and key != keys[0]:
            continue
        worlds.append(build_world(episode, brain=False))
        keys.append(key)
    forces = []
    for world in worlds:
        model, data = world.model, mujoco.MjData(world.model)
        data.qvel[:] = np.linspace(-0.5, 0.5, model.nv)
        mujoco.mj_forward(model, data)
        wrench = reference_wrenches(model, data, WaterConfig())
        qfrc = np.zeros(model.nv)
        for b in range(1, model.nbody):
            mujoco.mj_applyFT(model, data, wrench[b, :3], wrench[b, 3:], data.xipos[b], b, qfrc)
        np.testing.assert_allclose(data.qfrc_passive, qfrc, rtol=1e-9, atol=1e-9)
        forces.append(data.qfrc_passive.copy())
    assert worlds[0].model.nv == worlds[1].model.nv and not np.allclose(*forces)


def test_a_body_that_cannot_be_built_scores_worst_and_is_counted(monkeypatch):
    from aquaevo.creature.chain import ChainGenome

    real = ChainGenome.decode

    def fragile(self, genes):  # a body the decoder refuses when its first gene is large
        if genes[0] > 1.0:
            raise ValueError("creature.head: cannot be built (test)")
        return real(self, genes)

    monkeypatch.setattr(ChainGenome, "decode", fragile)
    pop = genomes(4, seed=2)
    pop[:, 0] = [0.0, 2.0, 0.0, 3.0]
    ev = BodyEvaluator(SETTINGS, threads=2)
    result = ev.evaluate(pop, reuse=False)
    assert np.isinf(result.fitness[[1, 3]]).all() and np.isfinite(result.fitness[[0, 2]]).all()
    assert result.diverged.tolist() == [False, True, False, True] and ev.refused == 2


def aquaevo(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
@pytest.mark.ray  # its last run is on Ray (pyproject.toml, markers)
def test_a_short_coevolution_runs_resumes_and_its_elite_replays_in_its_own_body(tmp_path):
    # the recipe's brain, the steering CPG (the network's chains: the map-elites tests below)
    cfg = tmp_path / "coevo.toml"
    cfg.write_text('[creature]\nkind = "chain"\n[morphology]\nevolve = true\n'
                   '[brain]\nkind = "cpg"\n[task]\nsteps = 60\n'
                   '[ga]\npopulation = 8\nelite = 2\nparents = 2\nrandom = 2\n'
                   '[run]\ngenerations = 3\n')
    whole, part = tmp_path / "whole", tmp_path / "part"
    out = aquaevo("evolve", "--config", cfg, "--seed", "1", "--out", whole, "--quiet")
    assert out.returncode == 0, out.stderr
    assert "[morphology]\nevolve = true" in (whole / "config.toml").read_text()
    short = tmp_path / "short.toml"
    short.write_text(cfg.read_text().replace("generations = 3", "generations = 2"))
    assert aquaevo("evolve", "--config", short, "--seed", "1", "--out", part,
                   "--quiet").returncode == 0
    text = (part / "config.toml").read_text().replace("generations = 2", "generations = 3")
    (part / "config.toml").write_text(text)
    assert aquaevo("evolve", "--resume", part, "--quiet").returncode == 0

    def rows(run):  # elapsed_s aside
        return [",".join(line.split(",")[:5] + line.split(",")[6:])
                for line in (run / "history.csv").read_text().splitlines()]

    assert rows(part) == rows(whole)
    replay = aquaevo("replay", whole)
    assert replay.returncode == 0 and "identical, bit for bit" in replay.stdout, replay.stderr
    analysis = aquaevo("analyze", whole, "--json")
    assert analysis.returncode == 0, analysis.stderr
    doc = json.loads(analysis.stdout)
    assert np.isfinite(doc["fitness"])
    # on Ray actors (each with its own worlds): the same history
    ray = aquaevo("evolve", "--config", cfg, "--seed", "1", "--out", tmp_path / "ray",
                  "--backend", "ray", "--quiet")
    assert ray.returncode == 0, ray.stderr
    assert rows(tmp_path / "ray") == rows(whole)


MAP = ('[creature]\nkind = "chain"\n[morphology]\nevolve = true\n[brain]\nhidden = 4\n'
       'biases = true\n[task]\nsteps = 60\n[optimizer]\nkind = "map-elites"\n'
       '[map_elites]\npopulation = 8\nemitters = 2\ncells = [5, 5]\n[run]\ngenerations = 4\n')


@pytest.mark.slow
def test_a_map_of_body_plans_keeps_its_archive_resumes_to_it_and_shows_any_cell(tmp_path):
    from aquaevo.experiment.rundir import read_archive

    cfg = tmp_path / "map.toml"
    cfg.write_text(MAP)
    whole, part = tmp_path / "whole", tmp_path / "part"
    assert aquaevo("evolve", "--config", cfg, "--out", whole, "--quiet").returncode == 0
    rows = read_archive(whole)
    assert len(rows) >= 3 and len({r["cell"] for r in rows}) == len(rows)
    assert all(0 <= r["cell"][0] < 5 and 0 <= r["cell"][1] < 5 for r in rows)
    assert all(2 <= r["fineness"] <= 20 and 0 <= r["bending_share"] <= 1 for r in rows)
    history = np.loadtxt(whole / "history.csv", delimiter=",", skiprows=1)
    assert min(r["fitness"] for r in rows) == history[:, 1].min()  # the map holds the best
    # stopped after 2 generations and resumed: the same history and the same archive, to the byte
    cfg2 = tmp_path / "map2.toml"
    cfg2.write_text(MAP.replace("generations = 4", "generations = 2"))
    assert aquaevo("evolve", "--config", cfg2, "--out", part, "--quiet").returncode == 0
    (part / "config.toml").write_text((part / "config.toml").read_text().replace(
        "generations = 2", "generations = 4"))
    assert aquaevo("evolve", "--resume", part, "--quiet").returncode == 0
    assert (part / "archive.csv").read_bytes() == (whole / "archive.csv").read_bytes()
    with np.load(part / "archive_genomes.npz") as a, np.load(whole / "archive_genomes.npz") as b:
        assert np.array_equal(a["genomes"], b["genomes"])
    # any cell's elite replays to its recorded fitness, and is analysed in its own body
    i, j = rows[-1]["cell"]
    replay = aquaevo("replay", whole, "--cell", f"{i},{j}")
    assert replay.returncode == 0 and "identical, bit for bit" in replay.stdout, replay.stderr
    doc = json.loads(aquaevo("analyze", whole, "--cell", f"{i},{j}", "--json").stdout)
    assert doc["cell"] == [i, j] and doc["body"]["kind"] == "chain"
    assert doc["fitness"] == rows[-1]["fitness"]
    assert doc["body"]["descriptors"]["fineness"] == pytest.approx(rows[-1]["fineness"])
    assert set(doc["body"]["descriptors"]) == {"fineness", "bending_share", "segments",
                                               "vertical_share"}
    empty = next((a, b) for a in range(5) for b in range(5)
                 if (a, b) not in {r["cell"] for r in rows})
    bad = aquaevo("analyze", whole, "--cell", f"{empty[0]},{empty[1]}")
    assert bad.returncode == 2 and "holds no elite; filled cells:" in bad.stderr
    assert "expected I,J" in aquaevo("replay", whole, "--cell", "3").stderr
    report = aquaevo("report", whole, "--cell", f"{i},{j}")
    assert report.returncode == 0, report.stderr
    assert (whole / "figures" / "archive.png").stat().st_size > 10_000
    assert f"(cell {i},{j})" in (whole / "report.html").read_text()


def test_map_elites_needs_bodies_that_evolve(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[optimizer]\nkind = "map-elites"\n')
    out = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "x")
    assert out.returncode == 2 and "map-elites maps body plans" in out.stderr


def test_an_exported_body_is_an_mjcf_creature_of_the_same_body(tmp_path):
    """The elite's body as a file: it passes the MJCF creature contract, and its world has the
    chain's masses, joints and servos (to the file's 6 significant digits) and the same fitness
    for one brain to 1e-4 over a short episode; `--creature body.xml` evolves it further."""
    from aquaevo.creature import MjcfCreature
    from aquaevo.creature.export import export_creature

    episode, _ = SETTINGS.body_of(genomes(1, seed=7)[0])
    n = len(episode.creature.segments)  # its last joint a spring (joint_spring), the rest servos
    chain = replace(episode.creature, padded_brain=False, joint_spring=(0.0,) * (n - 1) + (2.5,))
    path = export_creature(chain, tmp_path / "body.xml", start=episode.task.start)
    mine = build_world(replace(episode, creature=chain))
    theirs = build_world(replace(episode, creature=MjcfCreature(path=str(path), keep_gains=True)))
    a, b = mine.model, theirs.model
    np.testing.assert_allclose(b.body_mass, a.body_mass, rtol=2e-5)
    np.testing.assert_allclose(b.jnt_range, a.jnt_range, rtol=2e-5)
    np.testing.assert_allclose(b.jnt_stiffness, a.jnt_stiffness, rtol=2e-5)
    assert a.jnt_stiffness[n] > 0 and a.nu == b.nu == len(chain.actuator_names)
    np.testing.assert_allclose(b.actuator_gainprm[:, 0], a.actuator_gainprm[:, 0], rtol=2e-5)
    np.testing.assert_allclose(b.actuator_forcerange, a.actuator_forcerange, rtol=2e-5)
    brain = np.random.default_rng(3).normal(size=mine.layout.size) * 0.5
    assert mine.layout == theirs.layout
    f_mine, f_theirs = evaluate_serial(brain, mine), evaluate_serial(brain, theirs)
    assert f_theirs == pytest.approx(f_mine, rel=1e-4)
    out = aquaevo("evolve", "--creature", path, "--generations", "1", "--out", tmp_path / "run",
                  "--quiet", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    with pytest.raises(ValueError, match="--out must be a file ending in .xml"):
        export_creature(chain, tmp_path / "body.txt", start=episode.task.start)


def test_the_coevolution_recipe_is_the_physical_water_and_the_papers_task():
    from pathlib import Path

    from aquaevo.creature import FishDesign
    from aquaevo.experiment.settings import Settings, load_settings

    root = Path(__file__).resolve().parents[1]
    recipe = load_settings(root / "examples" / "coevolution.toml")
    water = load_settings(root / "examples" / "water.toml")
    assert recipe.morphology.evolve and recipe.optimizer.kind == "map-elites"
    assert recipe.water == water.water and recipe.task == Settings().task  # one light, 900 steps
    fish = build_world(EpisodeSettings(creature=FishDesign()), brain=False).model
    assert recipe.creature.body_volume == pytest.approx(fish.body_mass.sum() / 998.203, rel=1e-6)
    short = replace(recipe.episode, task=replace(recipe.task, steps=30))
    f = BodyEvaluator(short, threads=2).evaluate(genomes(4, seed=5, settings=short)).fitness
    assert np.all(np.isfinite(f))


@pytest.mark.parametrize("kind", ["sep-cmaes", "nevergrad"])
def test_other_optimizers_evolve_the_joint_genome(kind, tmp_path):
    from aquaevo.experiment.run import evolve
    from aquaevo.experiment.settings import Settings, replace_settings

    settings = replace_settings(Settings(creature=ChainDesign(),
                                         morphology=MorphologySettings(True)),
                                brain={"hidden": 4, "biases": True}, task={"steps": 30},
                                optimizer={"kind": kind}, cmaes={"population": 6},
                                nevergrad={"population": 6}, run={"generations": 2})
    summary = evolve(settings, tmp_path / kind, threads=2, progress=False)
    assert np.isfinite(summary["best"]) and summary["convergence"]["passed"]


def _describe_first_two(x):
    return np.stack([2 + 24 * (0.5 + 0.5 * np.tanh(x[:, 0])), 0.5 + 0.5 * np.tanh(x[:, 1])],
                    axis=1)


@pytest.mark.parametrize("mutation", [0, 2])
def test_map_elites_never_files_a_diverged_genome_and_resumes_exactly(mutation):
    from aquaevo.optim.factory import initial_sampler
    from aquaevo.optim.mapelites import MapElites, MapElitesSettings

    def make():
        return MapElites(6, MapElitesSettings(population=8 + mutation, emitters=2, cells=(4, 4),
                                              mutation_batch=mutation), seed=3, body_genes=2,
                         sampler=initial_sampler(1, 0.5), describe=_describe_first_two)

    opt, twin = make(), make()
    for g in range(5):
        x = opt.ask()
        fitness = np.abs(x).sum(axis=1)
        fitness[::3] = np.inf  # a third diverge
        opt.tell(fitness)
        if g == 2:
            twin.load_state_dict(opt.state_dict())
    elites = opt.elites()
    assert len(elites["fitness"]) and np.all(np.isfinite(elites["fitness"]))
    assert len(opt.archive) == len(elites["fitness"])  # nothing else in the archive
    x, y = opt.ask(), None
    for _ in range(2):  # the twin, restored after generation 2, asks what the run asked
        y = twin.ask()
        f = np.abs(y).sum(axis=1)
        f[::3] = np.inf
        twin.tell(f)
    y = twin.ask()
    assert np.array_equal(x, y)


def test_every_cell_keeps_the_best_genome_ever_evaluated_in_it():
    """MAP-Elites' rule: a cell's elite is the best of every genome whose descriptors fell in it
    (pyribs' batch insertion with a finite threshold_min let a worse genome replace it)."""
    from aquaevo.optim.factory import initial_sampler
    from aquaevo.optim.mapelites import MapElites, MapElitesSettings

    def describe(x):  # a coarse grid: many genomes of a generation share a cell
        return np.stack([2 + 24 * (0.5 + 0.5 * np.tanh(x[:, 0])),
                         0.5 + 0.5 * np.tanh(x[:, 1])], axis=1)

    opt = MapElites(5, MapElitesSettings(population=20, emitters=2, cells=(3, 3)), seed=1,
                    sampler=initial_sampler(1, 1.0), describe=describe)
    best: dict[tuple, float] = {}
    for _ in range(15):
        x = opt.ask()
        fitness = np.sin(3 * x).sum(axis=1) + np.abs(x).sum(axis=1)  # rugged
        fitness[::5] = np.inf
        opt.tell(fitness)
        cells = opt.archive.int_to_grid_index(opt.archive.index_of(describe(x)))
        for c, f in zip(map(tuple, cells), fitness, strict=True):
            if np.isfinite(f):
                best[c] = min(best.get(c, np.inf), float(f))
    elites = opt.elites()
    kept = {tuple(c): f for c, f in zip(elites["cell"], elites["fitness"], strict=True)}
    assert kept == best
    assert opt.best_fitness == min(best.values())
    # the end-of-run convergence check's candidates (should the elite fail it): the archive's
    # other elites, best first
    from aquaevo.experiment.run import _candidates

    candidates = _candidates(opt, None, 4)
    assert [f for _, f in candidates] == sorted(best.values())[1:5]
    assert not any(np.array_equal(g, opt.best_genome) for g, _ in candidates)


def test_the_mutation_emitter_varies_an_elites_body_and_keeps_its_brain():
    """map_elites.mutation_batch: genomes made from elites drawn from the archive, the body's
    genes moved, the brain's (mutation_brain_sigma = 0) exactly an elite's; the evolution
    strategies' genomes are those of a run without it (their seeds and start are unchanged)."""
    from aquaevo.optim.factory import initial_sampler
    from aquaevo.optim.mapelites import MapElites, MapElitesSettings

    def make(population, mutation):
        return MapElites(7, MapElitesSettings(population=population, emitters=2, cells=(4, 4),
                                              mutation_batch=mutation), seed=5, body_genes=3,
                         sampler=initial_sampler(1, 0.5), describe=_describe_first_two)

    opt, without = make(12, 4), make(8, 0)
    x = opt.ask()
    assert np.array_equal(x[:8], without.ask())  # the ES emitters' first asks, 4 + 4
    opt.tell(np.abs(x).sum(axis=1))
    for _ in range(3):
        elites = opt.elites()["genomes"]
        x = opt.ask()
        mutants = x[8:]
        for m in mutants:  # each is an elite of the archive, its body moved
            parent = elites[np.all(elites[:, 3:] == m[3:], axis=1)]
            assert len(parent) >= 1 and not np.array_equal(parent[0][:3], m[:3])
        opt.tell(np.abs(x).sum(axis=1))


def test_an_archive_over_the_plan_puts_every_body_in_its_plans_cell():
    """map_elites.descriptors = ["segments", "vertical_share"] on a 7 x 5 grid: a body's cell is
    its number of segments (2-8, one column each) and the share of its joints that bend up and
    down (five bins of 0.24 from -0.1), whatever its sizes."""
    from aquaevo.experiment.run import body_descriptors
    from aquaevo.optim.factory import initial_sampler
    from aquaevo.optim.mapelites import MapElites, MapElitesSettings

    episode = replace(SETTINGS, creature=ChainDesign(), morphology=MorphologySettings(True))
    names = ("segments", "vertical_share")
    settings = MapElitesSettings(population=40, emitters=2, cells=(7, 5), descriptors=names,
                                 sigma0=2.0)
    opt = MapElites(episode.genome_size, settings, seed=0, describe=body_descriptors(
        episode, names), sampler=initial_sampler(episode.layout.n_act, 2.0),
        body_genes=episode.body_genes)
    x = opt.ask()
    cells = opt.archive.int_to_grid_index(opt.archive.index_of(opt._measures))
    seen = set()
    for g, (i, j) in zip(x, cells, strict=True):
        body = episode.body_of(g)[0].creature
        vertical = sum(b == "vertical" for b in body.bending) / len(body.bending)
        assert i == len(body.segments) - 2 and j == min(4, int((vertical + 0.1) / 0.24))
        seen.add((i, j))
    assert len(seen) >= 8
    with pytest.raises(ValueError, match="map_elites.descriptors must be two different names"):
        MapElitesSettings(descriptors=("segments", "segments"))
    with pytest.raises(ValueError, match="fineness, bending_share, segments, vertical_share"):
        MapElitesSettings(descriptors=("segments", "fins"))


@pytest.mark.parametrize("bad, word", [({"mutation_batch": 20}, "mutation_batch"),
                                       ({"mutation_batch": 3}, "multiple"),
                                       ({"mutation_batch": 4, "mutation_sigma": 0},
                                        "mutation_sigma"),
                                       ({"mutation_brain_sigma": -1}, "mutation_brain_sigma")])
def test_bad_mutation_settings_are_refused(bad, word):
    from aquaevo.optim.mapelites import MapElitesSettings

    with pytest.raises(ValueError, match=word):
        MapElitesSettings(**bad)


def test_archive_files_of_different_generations_are_told_apart(tmp_path):
    from aquaevo.experiment.errors import RunError
    from aquaevo.experiment.rundir import load_cell, write_archive

    def elites(fitness):
        return {"cell": np.array([[0, 1], [2, 3]]), "measures": np.array([[3.0, 0.2], [9.0, 0.7]]),
                "fitness": np.array(fitness), "genomes": np.arange(8.0).reshape(2, 4)}

    write_archive(tmp_path, elites([5.0, 6.0]), ("fineness", "bending_share"))
    genome, info = load_cell(tmp_path, (2, 3), 4)
    assert genome.tolist() == [4.0, 5.0, 6.0, 7.0] and info == {"fitness": 6.0, "cell": (2, 3)}
    csv = (tmp_path / "archive.csv").read_text()
    write_archive(tmp_path, elites([5.0, 5.5]), ("fineness", "bending_share"))
    (tmp_path / "archive.csv").write_text(csv)  # the genomes of a later generation
    with pytest.raises(RunError, match="are of different generations"):
        load_cell(tmp_path, (2, 3), 4)


def test_the_half_dt_screen_keeps_out_of_the_archive_the_genomes_the_step_flatters(tmp_path):
    """map_elites.screen_half_dt: every genome that would enter the archive is re-simulated at
    dt/2 (its own body, as the convergence check does it) and told +inf when it changes by more
    than 3 %; the others are told their fitness. The chain at 1/120 s over 120 steps: some of a
    first generation change by more (both paths are exercised), and none of those is archived."""
    from aquaevo.evaluate import Evaluator
    from aquaevo.experiment.run import body_descriptors, half_dt_screen
    from aquaevo.experiment.settings import Settings, replace_settings
    from aquaevo.measure.convergence import refined, relative_change
    from aquaevo.optim.factory import make_optimizer

    settings = replace_settings(
        Settings(creature=ChainDesign(substeps=2), morphology=MorphologySettings(True)),
        brain={"hidden": 4, "biases": True}, task={"steps": 120},
        optimizer={"kind": "map-elites"},
        map_elites={"population": 8, "emitters": 2, "cells": [4, 4], "screen_half_dt": True})
    episode = settings.episode
    opt = make_optimizer("map-elites", settings.map_elites, size=episode.genome_size,
                         phases=episode.layout.n_act, seed=3, generations=2,
                         describe=body_descriptors(episode, settings.map_elites.descriptors),
                         body_genes=episode.body_genes)
    screen = half_dt_screen(settings, opt, 2)
    x = opt.ask()
    f = BodyEvaluator(episode, threads=2).evaluate(x).fitness
    enter = opt.would_enter(f)
    assert enter.tolist() == np.isfinite(f).tolist()  # an empty archive: every finite one
    told, episodes = screen(x, f)
    assert episodes == enter.sum() and screen.checked == enter.sum()
    for i in range(len(x)):
        body_episode, brain = episode.body_of(x[i])
        f2 = Evaluator(refined(body_episode, 2)).evaluate(brain[None], reuse=False).fitness[0]
        out = enter[i] and relative_change(f[i], f2) > 0.03
        assert told[i] == (np.inf if out else f[i])
    assert 0 < screen.rejected < enter.sum()
    opt.tell(told)
    archived = opt.elites()["genomes"]
    for i in np.flatnonzero(np.isinf(told) & np.isfinite(f)):
        assert not any(np.array_equal(x[i], g) for g in archived)
    # a run without the key has no screen
    plain = replace_settings(settings, map_elites={"screen_half_dt": False})
    assert half_dt_screen(plain, opt, 2) is None
    # in a run: the dt/2 episodes count in history.csv's evaluations, run.log says how many
    from aquaevo.experiment.run import evolve
    from aquaevo.experiment.rundir import read_history

    run = replace_settings(settings, run={"generations": 2})
    evolve(run, tmp_path / "r", threads=2, progress=False)
    line = next(t for t in (tmp_path / "r" / "run.log").read_text().splitlines()
                if "screen at dt/2: " in t)
    checked = int(line.split("screen at dt/2: ")[1].split()[0])
    assert read_history(tmp_path / "r")[-1, 6] == 2 * 8 + checked
