"""``aquaevo phototaxis``: the elite tested on lights it never saw (the held-out test).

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
        az, el, dist = light_angles(r["position"], start)
        az %= 360

        def m(x):
            return "n/a" if x is None else f"{x:.2f}"

        lines.append(f"  {az:6.1f}   {el:+8.1f}  {dist:8.2f}  {m(r['closest_m']):>7}  "
                     f"{m(r['final_m']):>5}  {'yes' if r['reached'] else 'no'}")
    return "\n".join(lines)


# --- the breakdown and the steering of docs/howto/phototaxis.md ---------------------------------

AZIMUTH_EDGES = tuple(range(-180, 181, 45))  # deg; 0 = straight ahead, + towards the right (+z)
ELEVATION_EDGES = (-30, -20, -10, 0, 10, 20, 30)  # deg


def light_angles(position, start) -> tuple[float, float, float]:
    """(azimuth in [-180, 180), elevation (deg), distance (m)) of a light seen from ``start``:
    azimuth 0 straight ahead (+x), positive towards +z (the creature's right at the start)."""
    v = np.asarray(position, dtype=float) - np.asarray(start, dtype=float)
    dist = float(np.linalg.norm(v))
    az = (math.degrees(math.atan2(v[2], v[0])) + 180.0) % 360.0 - 180.0
    return az, math.degrees(math.asin(v[1] / dist)), dist


def success_by(lights: list[dict], start, which: str, edges=None) -> list[dict]:
    """The share of ``lights`` (``phototaxis()['lights']``) reached, binned by ``which``
    ("azimuth" or "elevation", deg) between ``edges``: [{lo, hi, n, reached, rate}]."""
    index = {"azimuth": 0, "elevation": 1}[which]
    edges = edges or (AZIMUTH_EDGES if which == "azimuth" else ELEVATION_EDGES)
    angles = np.array([light_angles(r["position"], start)[index] for r in lights])
    reached = np.array([bool(r["reached"]) for r in lights])
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        last = hi == edges[-1]
        first = lo == edges[0]
        inside = ((angles >= lo - 1e-9) if first else (angles >= lo)) & \
            ((angles <= hi + 1e-9) if last else (angles < hi))
        n = int(inside.sum())
        out.append({"lo": lo, "hi": hi, "n": n, "reached": int(reached[inside].sum()),
                    "rate": float(reached[inside].mean()) if n else None})
    return out


def seen_from_above(light: dict) -> bool:
    """Whether a light of the summary (with its ``horizontal_closest_m``) was reached seen from
    above: the eyes came within REACHED_M of it in the horizontal plane."""
    d = light.get("horizontal_closest_m")
    return d is not None and d <= REACHED_M


def level_reach_limit(vertical_offset_m: float) -> bool:
    """Whether a light this far above or below the start depth can be reached at all by a
    creature that keeps its depth (a swimmer with vertical hinges only, righted by its
    ballast): only if the offset is within the reach distance."""
    return abs(vertical_offset_m) <= REACHED_M


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _beat_half(rec) -> int:
    """Half the control steps of one beat: the period of the median oscillator frequency, between
    0.25 and 2 s (a central difference over a whole period cancels the head's periodic wag)."""
    dt = float(rec.time[1] - rec.time[0])
    omega = float(np.median(rec.Omega)) if np.size(rec.Omega) else 0.0
    period = min(max(2 * np.pi / omega if omega > 0 else 0.5, 0.25), 2.0)
    return max(1, int(round(period / dt / 2)))


def _gains(rec, angle: np.ndarray, bearing: np.ndarray, rate_key: str) -> dict:
    """The least-squares slope, on sin(bearing), of the rate of ``angle`` over one beat (deg/s;
    positive: towards the light) and of each actuator's joint angle averaged over the beat (rad);
    the share of the time, among control steps with the light more than 15 deg off, that the
    angle moves towards it. None where the episode is too short to tell."""
    dt = float(rec.time[1] - rec.time[0])
    h = _beat_half(rec)
    i = np.arange(h, len(angle) - h)
    none = {rate_key: None, "towards_share": None,
            "bend_gain_rad": [None] * rec.joint_angle.shape[1]}
    if len(i) < 3:
        return none
    rate = np.degrees(angle[i + h] - angle[i - h]) / (2 * h * dt)
    s = np.sin(bearing[i])
    kernel = np.ones(2 * h + 1) / (2 * h + 1)
    bend = np.stack([np.convolve(q, kernel, mode="valid") for q in rec.joint_angle.T], axis=1)
    off = np.abs(bearing[i]) > math.radians(15)
    share = float(np.mean(np.sign(rate[off]) == np.sign(bearing[i][off]))) if off.any() else None
    if np.ptp(s) == 0:
        return none | {"towards_share": share}

    def slope(y):
        return float((s @ (y - y.mean())) / (s @ (s - s.mean())))

    return {rate_key: slope(rate), "towards_share": share,
            "bend_gain_rad": [slope(b) for b in bend.T]}


def _forward(rec) -> np.ndarray:
    """(T, 3): the head's forward axis (the first column of its rotation matrix), world frame."""
    w, x, y, z = rec.body_quat[:, 0].T
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=1)


def steering(rec, light) -> dict:
    """How the creature turns towards ``light`` in one recorded episode (top view).

    bearing: the light's direction from the eyes' mean, minus the head's heading (its x axis
    projected on the horizontal plane), positive when the light is on the head's +z side;
    turn rate: the heading's change over one beat, centred. Returns the slope of the turn rate
    on sin(bearing) (``turn_gain_deg_s``; positive: it turns towards the light), the share of the
    time it turns towards a light more than 15 deg off, and per actuator the slope of its joint
    angle on sin(bearing) (rad; which joint bends to which side)."""
    light = np.asarray(light, dtype=float)
    f = _forward(rec)
    heading = np.unwrap(np.arctan2(f[:, 2], f[:, 0]))
    eyes = rec.sensor_pos.mean(axis=1)
    bearing = _wrap(np.arctan2(light[2] - eyes[:, 2], light[0] - eyes[:, 0]) - heading)
    return _gains(rec, heading, bearing, "turn_gain_deg_s")


def pitching(rec, light) -> dict:
    """How the creature pitches towards ``light`` in one recorded episode (the vertical plane).

    elevation bearing: the light's elevation seen from the eyes' mean (above the horizontal)
    minus the head's pitch (its x axis above the horizontal), positive when the light is above
    where the head points; pitch rate: the pitch's change over one beat, centred. Returns the
    slope of the pitch rate on sin(elevation bearing) (``pitch_gain_deg_s``; positive: it
    pitches towards the light), the share of the time it pitches towards a light more than 15 deg
    above or below, and per actuator the slope of its joint angle on sin(elevation bearing)
    (rad; for the shark's fins: how far they pitch per unit of the light's elevation)."""
    light = np.asarray(light, dtype=float)
    f = _forward(rec)
    pitch = np.arcsin(np.clip(f[:, 1], -1.0, 1.0))
    gap = light - rec.sensor_pos.mean(axis=1)
    elevation = np.arctan2(gap[:, 1], np.hypot(gap[:, 0], gap[:, 2]))
    return _gains(rec, pitch, elevation - pitch, "pitch_gain_deg_s")


def sensor_drive(genome: np.ndarray, layout, inputs: np.ndarray, r_max: float,
                 omega_max: float) -> np.ndarray:
    """(2 n_act, n_in): the network's mean sensitivity d(R_i, Omega_i)/d(input) over the rows of
    ``inputs`` (recorded), in rad/s per unit of input, rows interleaved (R, Omega) actuator by
    actuator: which input drives which actuator's amplitude and frequency."""
    p = layout.unpack(genome)
    hidden = np.tanh(inputs @ p["W1"] + p["b1"])
    out = np.tanh(hidden @ p["W2"] + p["b2"])
    # d out_k / d x_j = (1 - out_k^2) sum_h W2[h, k] (1 - hidden_h^2) W1[j, h], per row
    jac = np.einsum("tk,hk,th,jh->tkj", 1 - out**2, p["W2"], 1 - hidden**2, p["W1"])
    scale = np.where(np.arange(layout.n_out) % 2 == 0, r_max, omega_max) / 2
    return jac.mean(axis=0) * scale[:, None]
