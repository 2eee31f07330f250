"""The quantitative analysis of swimming (the paper's future work), for any creature, from one
recorded episode (``aquaevo.evaluate.record``). Keys of ``aquaevo analyze --json``:

- ``body_length_m``: the creature's rest length along the head's x axis, over all its geoms;
- measured over the *steady window*, from 2 s after the start until the creature first comes
  within one body length of the light (the mean distance of its sensors, as ``min_distance_m``),
  or the end of the episode (``steady_window_s``: [start, end] in s; null measures when it is
  shorter than 1 s):
- ``body_lengths_per_s``: U / L, U the mean speed of the centre of mass along its mean direction
  e (its displacement over the window, over the window's duration);
- ``beat_frequency_hz``: the dominant frequency (the estimator of ``wave.frequency_hz``, searched
  over 0.5-5 Hz) of the tail tip's excursion, its position relative to the centre of mass across
  e. The band starts at 0.5 Hz because an elite may also swing its whole body slowly (one
  flatfish's tail swings 0.6 m at 0.1 Hz as it porpoises), which is not a beat;
- ``strouhal``: St = f A / U, A (``tail_amplitude_m``) the peak-to-peak of the excursion's
  component at f (twice its amplitude through a Hann window, along the major axis of the ellipse
  it traces: the peak-to-peak of a sinusoidal beat; Taylor, Nudds & Thomas 2003: cruising animals
  swim at St 0.2-0.4);
- ``slip_ratio``: U / V, V = 2 pi f ds / dphi the speed of the body wave, dphi/ds the slope of a
  least-squares line through the joints' phases against their rest position along the body (the
  wave measure over the window, its frequency searched over the beat's band 0.5-5 Hz), over the
  longest run of neighbouring joints that move (as ``wave`` defines it) when that run has at
  least 3 joints and a direction; null otherwise. Negative when the wave runs from tail to head;
- ``cost_of_transport``: the servos' positive work over the window, sum over physics steps of
  max(0, force x joint speed) dt, over mass x distance travelled (J/(kg m)).

When the centre of mass moved less than a tenth of a body length over the window, every measure
but the speed is null (a creature that does not swim has no beat, St, slip or cost of transport).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from aquaevo.creature.base import rest_geometry
from aquaevo.evaluate import Recording
from aquaevo.measure.signals import dominant_frequency, travelling_wave

STEADY_START_S = 2.0  # s: the start-up transient left out
BEAT_BAND = (0.5, 5.0)  # Hz: searched for the tail beat (fewer than ~6 beats a window is none)
MIN_WINDOW_S = 1.0  # s: a shorter steady window gives no measure


def steady_window(rec: Recording, light: np.ndarray, length: float, start_s: float = STEADY_START_S
                  ) -> tuple[int, int]:
    """Control-step indices [i0, i1] of the steady window."""
    dist = rec.light_distance(light)
    i0 = int(np.searchsorted(rec.time, start_s - 1e-9))
    near = np.flatnonzero(dist[i0:] <= length)
    i1 = i0 + int(near[0]) if len(near) else len(rec.time) - 1
    return min(i0, len(rec.time) - 1), i1


def _slip(angles: np.ndarray, i0: int, i1: int, dt: float, anchors: np.ndarray,
          speed: float) -> float | None:
    wave = travelling_wave(angles[i0:i1 + 1], dt, BEAT_BAND)
    if wave["direction"] == "none":
        return None
    lags = wave["phase_lag_rad"]
    best, run = [], []
    for i, lag in enumerate(lags):  # runs of neighbouring moving joints: lags that are known
        run = run + [i] if lag is not None else []
        if len(run) > len(best):
            best = list(run)
    if len(best) < 2:  # fewer than 3 joints
        return None
    joints = list(range(best[0], best[-1] + 2))
    phase = np.concatenate([[0.0], -np.cumsum([lags[i] for i in best])])  # phi along the body
    s = anchors[joints]
    slope = np.polyfit(s, phase, 1)[0]  # rad/m; negative for a head-to-tail wave
    if slope == 0:
        return None
    wave_speed = -2 * np.pi * wave["frequency_hz"] / slope
    return float(speed / wave_speed)


def swimming_measures(rec: Recording, model: mujoco.MjModel, light, root: str,
                      control_dt: float, wave_servos: list[int] | None = None,
                      wave_joints: list[int] | None = None) -> dict:
    """The measures of the module docstring (JSON-able: unknown values are null);
    ``wave_servos``: the servos (indices, front first) whose wave the slip is taken from (the
    creature's ``wave_actuators``; None: all); where the recording holds ``wave_angle`` (a
    creature's ``wave_joints``, some without a servo), its columns' hinges ``wave_joints`` (joint
    ids) instead."""
    wave_servos = list(range(model.nu)) if wave_servos is None else list(wave_servos)
    if rec.wave_angle is not None:
        if wave_joints is None or len(wave_joints) != rec.wave_angle.shape[1]:
            raise ValueError("a recording with wave_angle needs its wave_joints (joint ids)")
        joints, angles = list(wave_joints), rec.wave_angle
    else:
        joints = [model.actuator_trnid[i, 0] for i in wave_servos]
        angles = rec.joint_angle[:, wave_servos]
    light = np.asarray(light, dtype=float)
    root_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root)
    rest = rest_geometry(model, root_id)
    length = float(rest["length"])
    # the wave's joints' rest positions along the body, from the front (m)
    anchors = np.array([rest["front"] - rest["anchors"][j] for j in joints])
    i0, i1 = steady_window(rec, light, length)
    out = {"body_length_m": length,
           "steady_window_s": [float(rec.time[i0]), float(rec.time[i1])],
           "body_lengths_per_s": None, "beat_frequency_hz": None, "strouhal": None,
           "tail_amplitude_m": None, "slip_ratio": None, "cost_of_transport": None}
    duration = rec.time[i1] - rec.time[i0]
    if duration < MIN_WINDOW_S or rec.diverged:
        return out
    moved = rec.com[i1] - rec.com[i0]
    distance = float(np.linalg.norm(moved))
    speed = distance / duration
    out["body_lengths_per_s"] = float(speed / length)
    if distance < 0.1 * length:
        return out
    e = moved / distance
    rel = rec.tip[i0:i1 + 1] - rec.com[i0:i1 + 1]
    across = rel - np.outer(rel @ e, e)
    frequency, _ = dominant_frequency(across, control_dt, BEAT_BAND)
    # the component at f, through a Hann window (a slow swing of the whole body would leak into
    # a plain sum): it traces an ellipse of conjugate semi-diameters u, v; A = its major axis
    window = np.hanning(len(across))
    x = (across - across.mean(axis=0)) * window[:, None]
    phase = np.exp(-2j * np.pi * frequency * control_dt * np.arange(len(x)))
    c = phase @ x
    u, v = 2 * c.real / window.sum(), 2 * c.imag / window.sum()
    amplitude = 2 * math.sqrt(max(np.linalg.eigvalsh(np.outer(u, u) + np.outer(v, v))))
    out["beat_frequency_hz"] = frequency
    out["strouhal"] = float(frequency * amplitude / speed)
    out["tail_amplitude_m"] = amplitude
    out["slip_ratio"] = _slip(angles, i0, i1, control_dt, anchors, speed)
    work = float(rec.positive_work[i1] - rec.positive_work[i0])
    out["cost_of_transport"] = work / (rec.mass * distance)
    return out
