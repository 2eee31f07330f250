"""``aquaevo phototaxis``: the elite tested on lights it never saw (issue 11, item 3).

The held-out lights are drawn from the run's light distribution: each at a distance from the
start uniform in ``distance_m`` (default [2, 4] m), an azimuth uniform over the full circle about
the vertical axis (0: straight ahead, +x; behind the creature included) and an elevation uniform
in angle within +-``elevation_deg`` (default 30 deg). A run that trained on one light uses these
defaults. The default seed is ``HELD_OUT_OFFSET + run.seed`` (2^32 + the run's seed), a stream no
training uses (the GA draws from the run's seed itself). Each light's episode is the evaluation's
own (the light set in the simulation's state); its distance is measured as ``aquaevo analyze``
measures it: the mean distance of the sensors to the light, closest over the episode and final.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aquaevo.evaluate import record
from aquaevo.task.world import EpisodeSettings, build_world

HELD_OUT_OFFSET = 2**32
REACHED_M = 0.5  # a light is reached when the sensors come this close


@dataclass(frozen=True)
class LightDistribution:
    distance_m: tuple[float, float] = (2.0, 4.0)
    elevation_deg: float = 30.0

    def __post_init__(self) -> None:
        lo, hi = self.distance_m
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise ValueError(f"light distances must be 0 < lo <= hi (m), got {self.distance_m!r}")
        if not 0 <= self.elevation_deg <= 90:
            raise ValueError(f"the light elevation must be in [0, 90] deg, got "
                             f"{self.elevation_deg!r}")

    def sample(self, rng: np.random.Generator, n: int, start) -> np.ndarray:
        """(n, 3) positions (m) around ``start``."""
        d = rng.uniform(*self.distance_m, n)
        azimuth = rng.uniform(0.0, 2 * np.pi, n)
        elevation = np.radians(rng.uniform(-self.elevation_deg, self.elevation_deg, n))
        direction = np.stack([np.cos(elevation) * np.cos(azimuth), np.sin(elevation),
                              np.cos(elevation) * np.sin(azimuth)], axis=1)
        return np.asarray(start, dtype=float) + d[:, None] * direction


def held_out_seed(run_seed: int) -> int:
    return HELD_OUT_OFFSET + int(run_seed)


def light_distances(genome: np.ndarray, settings: EpisodeSettings, lights) -> list[dict]:
    """Per light: its position, the closest and final mean sensor distance (m), reached."""
    world = build_world(settings)
    out = []
    for light in np.asarray(lights, dtype=float):
        rec = record(genome, world=world, light=light)
        dist = np.linalg.norm(rec.sensor_pos - light, axis=2).mean(axis=1)
        closest = float(dist.min()) if not rec.diverged else math.inf
        out.append({"position": [float(v) for v in light], "closest_m": closest,
                    "final_m": float(dist[-1]) if not rec.diverged else math.inf,
                    "reached": bool(closest <= REACHED_M)})
    return out


def phototaxis(genome: np.ndarray, settings: EpisodeSettings, *, run_seed: int,
               n_lights: int = 32, seed: int | None = None,
               distribution: LightDistribution | None = None) -> dict:
    """The held-out test (JSON-able; a diverged episode's distances are null)."""
    seed = held_out_seed(run_seed) if seed is None else int(seed)
    lights = (distribution or LightDistribution()).sample(np.random.default_rng(seed), n_lights,
                                                         settings.task.start)
    results = light_distances(genome, settings, lights)
    closest = [r["closest_m"] for r in results]
    for r in results:
        for key in ("closest_m", "final_m"):
            r[key] = r[key] if math.isfinite(r[key]) else None
    return {"seed": seed, "n_lights": n_lights,
            "success_rate": sum(r["reached"] for r in results) / n_lights,
            "median_closest_m": float(np.median(closest)) if n_lights else None,
            "lights": results}


def format_phototaxis(doc: dict, start) -> str:
    lines = [f"held-out lights: {doc['n_lights']} (seed {doc['seed']}); reached (<= "
             f"{REACHED_M} m): {100 * doc['success_rate']:.0f} %; median closest "
             f"{doc['median_closest_m']:.2f} m",
             "  azimuth  elevation  distance  closest  final  reached"]
    for r in doc["lights"]:
        v = np.array(r["position"]) - np.asarray(start)
        dist = float(np.linalg.norm(v))
        az = math.degrees(math.atan2(v[2], v[0])) % 360
        el = math.degrees(math.asin(v[1] / dist))

        def m(x):
            return "n/a" if x is None else f"{x:.2f}"

        lines.append(f"  {az:6.1f}   {el:+8.1f}  {dist:8.2f}  {m(r['closest_m']):>7}  "
                     f"{m(r['final_m']):>5}  {'yes' if r['reached'] else 'no'}")
    return "\n".join(lines)
