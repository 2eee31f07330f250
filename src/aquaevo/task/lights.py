"""Lights for training and testing (docs/howto/phototaxis.md).

- ``LightDistribution``: each light at a distance from the start uniform in [lo, hi], an azimuth
  uniform over the full circle about the vertical axis (0: straight ahead, +x), an elevation
  uniform in angle within +-elevation;
- ``TrainingLights``: the K lights a run trains on, drawn from the run's distribution by a
  random stream of their own (``SeedSequence([run seed, LIGHT_STREAM])``, never the GA's), once
  for the run or anew every generation; its state goes into the checkpoint; or the fixed list
  ``task.lights``;
- ``motionless_genome``: a genome whose every servo is commanded exactly 0 rad/s (its fitness is
  bit for bit the motionless fitness of ``aquaevo analyze``), so that the per-light normalisation
  is computed in the same batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aquaevo.brain.config import GenomeLayout

LIGHT_STREAM = 0x11A7  # the light stream's key beside the run's seed


@dataclass(frozen=True)
class LightDistribution:
    distance_m: tuple[float, float] = (2.0, 4.0)
    elevation_deg: float = 30.0

    def __post_init__(self) -> None:
        lo, hi = self.distance_m
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
            raise ValueError(f"light distances must be 0 < lo <= hi (m), got {self.distance_m!r}")
        if not 0 <= self.elevation_deg <= 90:
            raise ValueError(f"the light elevation must be in [0, 90] deg, got "
                             f"{self.elevation_deg!r}")

    @classmethod
    def of_task(cls, task) -> LightDistribution:
        return cls(tuple(task.light_distance_m), task.light_elevation_deg)

    def sample(self, rng: np.random.Generator, n: int, start) -> np.ndarray:
        """(n, 3) positions (m) around ``start``."""
        d = rng.uniform(*self.distance_m, n)
        azimuth = rng.uniform(0.0, 2 * np.pi, n)
        elevation = np.radians(rng.uniform(-self.elevation_deg, self.elevation_deg, n))
        direction = np.stack([np.cos(elevation) * np.cos(azimuth), np.sin(elevation),
                              np.cos(elevation) * np.sin(azimuth)], axis=1)
        return np.asarray(start, dtype=float) + d[:, None] * direction


class TrainingLights:
    """The lights of a multi-light run, generation by generation."""

    def __init__(self, task, seed: int) -> None:
        self.task = task
        self.rng = np.random.default_rng(np.random.SeedSequence([int(seed), LIGHT_STREAM]))
        self.current: np.ndarray | None = None
        if task.lights is not None:
            self.current = np.array(task.lights, dtype=float)

    def for_generation(self) -> np.ndarray:
        """(K, 3) lights of the next generation (the same every generation unless resampled)."""
        if self.current is None or (self.task.resample_lights and self.task.lights is None):
            self.current = LightDistribution.of_task(self.task).sample(
                self.rng, self.task.n_lights, self.task.start)
        return self.current

    def state_dict(self) -> dict:
        return {"rng": self.rng.bit_generator.state,
                "current": None if self.current is None else self.current.tolist()}

    def load_state_dict(self, state: dict) -> None:
        self.rng.bit_generator.state = state["rng"]
        self.current = None if state["current"] is None else np.array(state["current"])


def motionless_genome(layout: GenomeLayout) -> np.ndarray:
    """Every R output saturated at exactly -1 (R = 0): one hidden unit takes the first phase
    input (phi_0 / pi = 0.5) times 100, tanh(50) = 1.0 exactly, and every R output takes it
    times -100, tanh(-100) = -1.0 exactly. The steering CPG's: every gene 0, so that each servo
    holds its joint at 0 (no amplitude, no offset, no steering), where it rests."""
    if layout.kind == "cpg":
        return np.zeros(layout.size)
    n = layout.n_act
    w1 = np.zeros((layout.n_in, layout.n_hidden))
    w2 = np.zeros((layout.n_hidden, layout.n_out))
    w1[6 * n, 0] = 100.0
    w2[0, 0::2] = -100.0
    parts = [w1.ravel()]
    if layout.biases:
        parts.append(np.zeros(layout.n_hidden))
    parts.append(w2.ravel())
    if layout.biases:
        parts.append(np.zeros(layout.n_out))
    parts.append(np.full(n, np.pi / 2))
    return np.concatenate(parts)
