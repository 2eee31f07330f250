"""The GA on its own: operators' statistics, elitism, ask/tell, state, standard functions."""

import math

import numpy as np
import pytest

from aquaevo.optim import GA, GASettings, blx_alpha, gaussian_mutation


def test_blx_children_lie_in_the_expanded_interval_and_fill_it():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=2000), rng.normal(size=2000)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    d = hi - lo
    c1, c2 = blx_alpha(a, b, 0.5, rng)
    for c in (c1, c2):
        assert np.all(c >= lo - 0.5 * d) and np.all(c <= hi + 0.5 * d)
    # uniform on the interval: its position in it averages 1/2, a quarter falls outside [lo, hi]
    u = (c1 - (lo - 0.5 * d)) / (2 * d)
    assert abs(u.mean() - 0.5) < 0.02
    outside = np.mean((c1 < lo) | (c1 > hi))
    assert abs(outside - 0.5) < 0.04  # alpha = 0.5: the extension is half of the 2 d interval


def test_mutation_rate_is_within_binomial_bounds():
    rng = np.random.default_rng(1)
    x = np.zeros((100, 2033))
    y = gaussian_mutation(x, 0.05, 0.2, rng)
    n = x.size
    changed = int(np.count_nonzero(y))
    sd = math.sqrt(n * 0.05 * 0.95)
    assert abs(changed - 0.05 * n) < 5 * sd
    assert np.std(y[y != 0]) == pytest.approx(0.2, rel=0.03)


def test_population_structure_is_the_papers():
    ga = GA(10, seed=3)
    pop = ga.ask()
    assert pop.shape == (20, 10)
    fitness = np.arange(20.0)[::-1]  # the last individual is the best
    ga.tell(fitness)
    nxt = ga.ask()
    order = np.argsort(fitness)
    np.testing.assert_array_equal(nxt[:5], pop[order[:5]])  # elite unchanged, best first
    assert not any(np.array_equal(row, p) for row in nxt[15:] for p in pop)  # 5 new randoms


def test_nan_and_inf_never_become_the_best():
    ga = GA(4, seed=0)
    fitness = np.full(20, np.nan)
    fitness[3] = np.inf
    fitness[7] = -np.inf
    ga.tell(fitness)
    assert ga.best_genome is None and ga.best_fitness == math.inf
    f2 = np.full(20, np.nan)
    f2[5] = 12.0
    pop = ga.ask()
    ga.tell(f2)
    np.testing.assert_array_equal(ga.best_genome, pop[5])
    assert ga.best_fitness == 12.0
    assert np.array_equal(ga.ask()[0], pop[5])  # ranked first: kept


def sphere(x):
    return np.sum(x**2, axis=1)


def rastrigin(x):
    return 10 * x.shape[1] + np.sum(x**2 - 10 * np.cos(2 * np.pi * x), axis=1)


@pytest.mark.parametrize(("f", "n", "generations", "target"),
                         [(sphere, 10, 300, 1e-2), (rastrigin, 3, 300, 1.0)])
def test_ga_solves_standard_functions_and_its_best_never_worsens(f, n, generations, target):
    ga = GA(n, GASettings(init_sigma=2.0), seed=0)
    bests = []
    for _ in range(generations):
        x = ga.ask()
        ga.tell(f(x))
        bests.append(ga.best_fitness)
    assert np.all(np.diff(bests) <= 0)
    assert bests[-1] < target, bests[-1]
    assert f(ga.best_genome[None])[0] == ga.best_fitness


def test_state_dict_round_trip_continues_identically():
    def run(ga, k):
        out = []
        for _ in range(k):
            x = ga.ask()
            ga.tell(sphere(x))
            out.append(ga.ask().copy())
        return out

    a = GA(6, seed=9)
    run(a, 5)
    state = a.state_dict()
    b = GA(6, seed=12345)
    b.load_state_dict(state)
    for xa, xb in zip(run(a, 5), run(b, 5), strict=True):
        np.testing.assert_array_equal(xa, xb)
    with pytest.raises(ValueError, match="other settings"):
        GA(6, GASettings(population=30)).load_state_dict(state)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"population": 8}, r"ga.population \(8\) must be at least ga.elite \+ ga.random"),
        ({"crossover_rate": 1.5}, "ga.crossover_rate must be a probability in"),
        ({"mutation_rate": -0.1}, "ga.mutation_rate must be a probability"),
        ({"elite": 2.5}, "ga.elite must be an integer"),
        ({"mutation_sigma": float("inf")}, "ga.mutation_sigma must be a finite number"),
    ],
)
def test_impossible_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        GASettings(**kwargs)


def test_tell_checks_its_input():
    ga = GA(3)
    with pytest.raises(ValueError, match="tell\\(\\) needs 20 fitness values"):
        ga.tell(np.zeros(19))
