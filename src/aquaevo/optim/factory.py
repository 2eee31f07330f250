"""The run's optimizer by ``[optimizer] kind``, built from that optimizer's own settings, and the
initial distribution of genomes it starts from."""

from __future__ import annotations

import numpy as np

from aquaevo.optim.base import Sampler
from aquaevo.optim.cmaes import CMAES, CMAESSettings
from aquaevo.optim.ga import GA, GASettings
from aquaevo.optim.mapelites import MapElites, MapElitesSettings
from aquaevo.optim.ng import Nevergrad, NevergradSettings


def initial_sampler(phases: int, sigma: float) -> Sampler:
    """The initial distribution: every weight N(0, sigma^2), the phases (the last ``phases``
    genes, rad) U[0, 2 pi)."""

    def sample(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
        x = rng.normal(0.0, sigma, (count, n))
        x[:, n - phases:] = rng.uniform(0.0, 2 * np.pi, (count, phases))
        return x

    return sample


def initial_genome(size: int, phases: int, rng: np.random.Generator,
                   sigma: float = GASettings().init_sigma) -> np.ndarray:
    """One genome (size,) from the GA's initial distribution (the sampler a run uses)."""
    return initial_sampler(phases, sigma)(rng, 1, size)[0]


def make_optimizer(kind: str,
                   options: GASettings | CMAESSettings | NevergradSettings | MapElitesSettings,
                   *, size: int, phases: int, seed: int, generations: int, describe=None,
                   body_genes: int | None = None):
    """The optimizer ``kind`` (``ga``, ``cmaes``, ``sep-cmaes``, ``nevergrad``, ``map-elites``)
    over genomes of ``size`` genes whose last ``phases`` are phases, with its settings section
    ``options``, seeded by ``seed``; ``generations``: the run's (nevergrad's budget is generations
    x population); ``describe(genomes) -> (P, 2)``: map-elites' descriptors, ``body_genes``: how
    many genes (first) are the body's."""
    if kind == "ga":
        return GA(size, options, seed=seed, sampler=initial_sampler(phases, options.init_sigma))
    if kind in ("cmaes", "sep-cmaes"):
        return CMAES(size, options, separable=kind == "sep-cmaes", seed=seed,
                     sampler=initial_sampler(phases, options.init_sigma))
    if kind == "nevergrad":
        return Nevergrad(size, options, seed=seed, budget=generations * options.population)
    if kind == "map-elites":
        if describe is None:
            raise ValueError("optimizer.kind = map-elites needs the genomes' descriptors")
        return MapElites(size, options, seed=seed, describe=describe, body_genes=body_genes,
                         sampler=initial_sampler(phases, GASettings().init_sigma))
    raise ValueError(f"optimizer.kind must be one of ga, cmaes, sep-cmaes, nevergrad, map-elites, "
                     f"got {kind!r}")


def optimizer_label(kind: str, nevergrad_optimizer: str | None = None) -> str:
    """The optimizer in words, e.g. ``ga``, ``sep-cmaes``, ``nevergrad DE``."""
    return f"nevergrad {nevergrad_optimizer}" if kind == "nevergrad" else kind
