"""The optimizers beside the GA (pycma's CMA-ES and sep-CMA-ES, nevergrad) behind one ask/tell:
they optimise, are deterministic with their seed, leave NumPy's global generator alone, turn a
diverged (+inf) fitness into a finite worst, restart (IPOP), and continue exactly from their
state; and runs with them: settings, errors, evaluations, resume after kill -9."""

import math

import numpy as np
import pytest

from aquaevo.optim.base import finite_fitness
from aquaevo.optim.cmaes import CMAES, MAX_FULL_GENES, CMAESSettings
from aquaevo.optim.ga import GA, gaussian_sampler
from aquaevo.optim.ng import Nevergrad, NevergradSettings


def sphere(x):
    return np.sum((x - 1.0) ** 2, axis=1)


def make(kind, n=10, seed=0, **kw):
    if kind == "ga":
        return GA(n, seed=seed)
    if kind in ("cmaes", "sep-cmaes"):
        return CMAES(n, CMAESSettings(**kw), separable=kind == "sep-cmaes", seed=seed,
                     sampler=gaussian_sampler(0.5))
    return Nevergrad(n, NevergradSettings(**kw), seed=seed, budget=4000)


KINDS = ["ga", "cmaes", "sep-cmaes", "nevergrad"]


def run(opt, generations, f=sphere):
    for _ in range(generations):
        opt.tell(f(opt.ask()))
    return opt


@pytest.mark.parametrize("kind", ["cmaes", "sep-cmaes", "nevergrad"])
def test_each_library_optimizer_minimises_a_sphere(kind):
    opt = make(kind)
    start = float(sphere(opt.ask()).min())
    run(opt, 120)
    assert opt.best_fitness < (1e-3 if "cma" in kind else 0.1) * start  # DE is slower
    assert opt.best_fitness == pytest.approx(float(sphere(opt.best_genome[None])[0]), abs=0)


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_asks_other_seed_other_asks_and_the_global_rng_is_untouched(kind):
    # NumPy's legacy global generator, which pycma uses unless told otherwise
    np.random.seed(123)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a = run(make(kind, seed=4), 5).ask()
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002  (not disturbed)
    np.random.seed(999)  # noqa: NPY002  (nor read)
    b = run(make(kind, seed=4), 5).ask()
    c = run(make(kind, seed=5), 5).ask()
    assert np.array_equal(a, b) and not np.array_equal(a, c)


@pytest.mark.parametrize("kind", KINDS)
def test_state_dict_continues_exactly(kind):
    a = run(make(kind, seed=2), 7)
    state = a.state_dict()
    b = make(kind, seed=99)  # another seed: everything must come from the state
    b.load_state_dict(state)
    for _ in range(4):
        xa, xb = a.ask(), b.ask()
        assert np.array_equal(xa, xb)
        a.tell(sphere(xa))
        b.tell(sphere(xb))
    assert a.best_fitness == b.best_fitness and a.generation == b.generation == 11


@pytest.mark.parametrize("kind", KINDS)
def test_diverged_individuals_reach_the_library_finite_and_never_become_the_best(kind):
    opt = make(kind)
    told = []

    def f(x):
        v = sphere(x)
        v[::3] = np.inf
        v[1] = np.nan
        told.append(v)
        return v

    run(opt, 6, f)
    assert math.isfinite(opt.best_fitness)
    finite = np.concatenate([v[np.isfinite(v)] for v in told])
    assert opt.best_fitness == finite.min()
    if kind != "ga":  # the library's own record holds finite values only
        assert np.all(np.isfinite(opt.ask()))


def test_finite_fitness_is_worse_than_every_finite_value_told_so_far():
    f = finite_fitness(np.array([3.0, np.inf, -2.0, np.nan, -np.inf]))
    assert np.all(np.isfinite(f)) and f[0] == 3.0 and f[2] == -2.0
    assert f[1] == f[3] == f[4] > 3.0
    # a batch all diverged is still told worse than what came before (e.g. a DE parent)
    assert np.all(finite_fitness(np.array([np.inf, np.inf]), worst_told=5000.0) > 5000.0)
    assert np.all(finite_fitness(np.array([np.inf]), worst_told=1e31) > 1e31)


def test_a_sequential_nevergrad_optimizer_never_prefers_a_diverged_candidate():
    """OnePlusOne (population 1) on 1000 + sphere, diverging wherever x[0] > 0.5: each batch is
    one candidate, so a diverged one is all its batch, yet it must never look best."""
    opt = make("nevergrad", n=4, optimizer="OnePlusOne", population=1)

    def f(x):
        v = 1000 + sphere(x)
        v[x[:, 0] > 0.5] = np.inf
        return v

    run(opt, 300, f)
    rec = opt.opt.provide_recommendation().value
    assert rec[0] <= 0.5 and opt.best_genome[0] <= 0.5


def test_ipop_restart_doubles_the_population_when_pycma_says_stop():
    opt = make("sep-cmaes", n=6, restarts=2, population=6)
    flat = lambda x: np.zeros(len(x))  # noqa: E731  a flat fitness: pycma stops (tolflatfitness)
    sizes = []
    for _ in range(12):
        x = opt.ask()
        sizes.append(len(x))
        opt.tell(flat(x))
    assert opt.restarts_done == 2 and sizes[0] == 6 and sizes[-1] == 24
    assert sorted(set(sizes)) == [6, 12, 24]


def test_restarts_survive_a_state_round_trip_every_generation():
    """Saved and loaded (through the checkpoint's own JSON + arrays split) at every generation,
    across two IPOP restarts: the same asks as never interrupted."""
    import json

    def fitness(x):  # flat for a while: pycma stops, and the restarts follow
        return np.zeros(len(x)) if len(x) < 24 else sphere(x)

    a = make("sep-cmaes", n=6, restarts=2, population=6)
    b = make("sep-cmaes", n=6, restarts=2, population=6)
    for _ in range(16):
        xa, xb = a.ask(), b.ask()
        assert np.array_equal(xa, xb)
        a.tell(fitness(xa))
        b.tell(fitness(xb))
        state = b.state_dict()
        plain = json.loads(json.dumps({k: v for k, v in state.items()
                                       if not isinstance(v, np.ndarray)}))
        b = make("sep-cmaes", n=6, seed=99, restarts=2, population=6)  # state, not seed
        b.load_state_dict({**plain, **{k: v.copy() for k, v in state.items()
                                       if isinstance(v, np.ndarray)}})
    assert a.restarts_done == b.restarts_done == 2


def test_init_best_of_starts_the_strategy_at_the_best_of_its_draws():
    opt = make("sep-cmaes", n=5, init_best_of=7, population=4, sigma0=0.01)
    first = opt.ask()
    assert first.shape == (7, 5) and opt.es is None
    f = sphere(first)
    f[2] = np.inf  # a diverged draw is never the start
    opt.tell(f)
    np.testing.assert_array_equal(opt.es.mean, first[int(np.argmin(np.where(np.isfinite(f), f,
                                                                             np.inf)))])
    assert opt.ask().shape == (4, 5) and opt.generation == 1
    # its state before and after the start continues exactly
    a, b = make("sep-cmaes", n=5, init_best_of=7), make("sep-cmaes", n=5, seed=9, init_best_of=7)
    b.load_state_dict(a.state_dict())
    for _ in range(3):
        xa, xb = a.ask(), b.ask()
        assert np.array_equal(xa, xb)
        a.tell(sphere(xa))
        b.tell(sphere(xb))
        b2 = make("sep-cmaes", n=5, seed=11, init_best_of=7)
        b2.load_state_dict(b.state_dict())
        b = b2


def test_settings_are_checked():
    for kwargs, message in [({"sigma0": 0.0}, "cmaes.sigma0 must be a finite number > 0"),
                            ({"population": 1}, "cmaes.population must be an integer >= 2"),
                            ({"restarts": -1}, "cmaes.restarts must be an integer >= 0"),
                            ({"incpopsize": 0.5}, "cmaes.incpopsize must be >= 1"),
                            ({"init_best_of": 0},
                             "cmaes.init_best_of must be an integer in 1..10,000")]:
        with pytest.raises(ValueError, match=message):
            CMAESSettings(**kwargs)
    with pytest.raises(ValueError, match="has 3000 genes, more than its limit of 2500"):
        make("cmaes", n=MAX_FULL_GENES + 500)
    with pytest.raises(ValueError, match="'DEE' is not in nevergrad's registry; did you mean"):
        NevergradSettings(optimizer="DEE").check()
    with pytest.raises(ValueError, match="nevergrad.population must be an integer >= 1"):
        NevergradSettings(population=0)
    # names that fail on this machine are refused before a run, in one line
    for name in ("AXP", "BayesOptimBO", "DS9"):
        with pytest.raises(ValueError) as err:
            NevergradSettings(optimizer=name, population=2).check()
        text = str(err.value)
        assert f"nevergrad.optimizer {name!r}" in text and "\n" not in text, text
        assert "cannot run here" in text or "is sequential" in text


def test_the_shipped_recipe_sets_only_the_optimizer_and_the_generations():
    import tomllib
    from pathlib import Path

    from aquaevo.experiment.settings import Settings, load_settings

    path = Path(__file__).resolve().parents[1] / "examples" / "optimizer.toml"
    doc = tomllib.loads(path.read_text())
    kind = doc["optimizer"]["kind"]
    section = {"sep-cmaes": "cmaes"}.get(kind, kind)
    assert set(doc) <= {"optimizer", section, "run"} and set(doc["run"]) == {"generations"}
    settings = load_settings(path)
    default = Settings()
    assert settings.episode == default.episode  # the GA's task, creature and physics
    ga = default.ga  # the GA's budget: all at first, then the elites' fitness is reused
    budget = ga.population + (default.run.generations - 1) * (ga.population - ga.elite)
    assert budget == 7505
    from aquaevo.optim.cmaes import default_population

    population = settings.population or default_population(settings.episode.layout.size)
    assert settings.run.generations * population <= budget / 4
