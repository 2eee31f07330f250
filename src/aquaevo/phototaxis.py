"""``aquaevo phototaxis``: the elite tested on lights it never saw (issue 11, item 3).

The held-out lights are drawn from the run's light distribution (``task.light_distance_m``,
default [2, 4] m from the start; any azimuth about the vertical axis, behind the creature
included; an elevation uniform in angle within +-``task.light_elevation_deg``, default 30 deg;
``aquaevo.task.lights``). A run that trained on one light has these defaults. The default seed
is ``HELD_OUT_OFFSET + run.seed`` (2^32 + the run's seed), a stream no training uses (the GA
draws from the run's seed, the training lights from ``SeedSequence([seed, LIGHT_STREAM])``).
Each light's episode is the evaluation's own (the light set in the simulation's state); its
distance is measured as ``aquaevo analyze``
measures it: the mean distance of the sensors to the light, closest over the episode and final.
"""

from __future__ import annotations

import math

import numpy as np

from aquaevo.evaluate import record
from aquaevo.task.lights import LightDistribution
from aquaevo.task.world import EpisodeSettings, build_world

HELD_OUT_OFFSET = 2**32
REACHED_M = 0.5  # a light is reached when the sensors come this close


def held_out_seed(run_seed: int) -> int:
    return HELD_OUT_OFFSET + int(run_seed)


def light_distances(genome: np.ndarray, settings: EpisodeSettings, lights) -> list[dict]:
    """Per light: its position, the closest and final mean sensor distance (m), reached."""
    world = build_world(settings)
    out = []
    for light in np.asarray(lights, dtype=float):
        rec = record(genome, world=world, light=light)
        dist = rec.light_distance(light)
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
    distribution = distribution or LightDistribution.of_task(settings.task)
    lights = distribution.sample(np.random.default_rng(seed), n_lights, settings.task.start)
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
