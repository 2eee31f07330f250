"""Signals of a recorded episode: the dominant frequency of several signals and the travelling
wave of joint angles (the ``wave`` of ``aquaevo analyze``).

The wave measure. The joint angles theta_i(t) (front joint first), each less its mean, are
projected on e^(-i 2 pi f t): ``frequency_hz`` is the f in [0.1, 5] Hz (grid of 0.001 Hz) that
maximises the summed power sum_i |c_i(f)|^2 (a 0.005 Hz grid, refined to 0.0002 Hz around
its peak); ``amplitude_rad[i]`` = 2 |c_i(f)| / N (the amplitude
of joint i's component at that frequency, rad); its phase is phi_i = arg c_i(f). The lag between
neighbouring joints is ``phase_lag_rad[i]`` = wrap(phi_i - phi_i+1) in (-pi, pi]: positive when
joint i leads joint i + 1, i.e. when the wave runs from head to tail (theta_i = A sin(2 pi f t - i
lag) gives exactly that lag). A joint *moves* when its amplitude is at least 0.05 rad and at least
a quarter of the largest joint amplitude (the phase of a joint that barely moves is noise: an
evolved gait that holds its front joint to 3 degrees while the others swing 40-50 degrees would
otherwise have its direction decided by that noise). ``direction`` is ``head_to_tail`` when every
lag between neighbouring joints that move lies in (0.15, pi - 0.15), ``tail_to_head`` when every
one lies in (-pi + 0.15, -0.15), and ``none`` otherwise (a standing wave, an anti-phase flap,
fewer than two moving neighbours, or mixed signs). A lag involving a joint that does not move is
reported as null.
"""

from __future__ import annotations

import numpy as np

MIN_AMPLITUDE = 0.05  # rad: a joint moving less is "not moving" for the wave's direction
MIN_RELATIVE_AMPLITUDE = 0.25  # nor is one moving less than this fraction of the largest
LAG_MARGIN = 0.15  # rad: lags within this of 0 or pi give no direction
FREQ_RANGE = (0.1, 5.0)  # Hz, searched on a 0.005 Hz grid, then refined to 0.0002 Hz


def dominant_frequency(signals: np.ndarray, dt: float, band: tuple[float, float] = FREQ_RANGE
                       ) -> tuple[float, np.ndarray]:
    """The f in ``band`` (Hz) maximising the summed power of signals (T, n) sampled every ``dt``
    s, each less its mean (a 0.005 Hz grid, refined to 0.0002 Hz around its peak), and each
    signal's complex coefficient sum_t x(t) e^(-i 2 pi f t) there."""
    x = np.asarray(signals, dtype=float)
    x = x - x.mean(axis=0)
    t = np.arange(len(x)) * dt

    def peak(grid):
        coef = np.exp(-2j * np.pi * grid[:, None] * t[None, :]) @ x  # (F, n)
        k = int(np.argmax(np.sum(np.abs(coef) ** 2, axis=1)))
        return grid[k], coef[k]

    f0, _ = peak(np.arange(band[0], band[1] + 1e-9, 0.005))
    lo, hi = max(band[0], f0 - 0.005), min(band[1], f0 + 0.005)
    frequency, c = peak(np.arange(lo, hi + 1e-12, 0.0002))
    return float(frequency), c


def travelling_wave(angles: np.ndarray, dt: float, band: tuple[float, float] = FREQ_RANGE
                    ) -> dict:
    """The wave measure of joint angles (T, n_joints) sampled every ``dt`` s, its frequency
    searched over ``band`` (Hz); see the module."""
    x = np.asarray(angles, dtype=float)
    frequency, c = dominant_frequency(x, dt, band)
    amplitude = 2 * np.abs(c) / len(x)
    phase = np.angle(c)
    moving = (amplitude >= MIN_AMPLITUDE) & (amplitude >= MIN_RELATIVE_AMPLITUDE * amplitude.max())
    lags: list[float | None] = []
    for i in range(len(c) - 1):
        if moving[i] and moving[i + 1]:
            lag = (phase[i] - phase[i + 1] + np.pi) % (2 * np.pi) - np.pi
            lags.append(float(np.pi if lag == -np.pi else lag))
        else:
            lags.append(None)
    known = [lag for lag in lags if lag is not None]
    if known and all(LAG_MARGIN < lag < np.pi - LAG_MARGIN for lag in known):
        direction = "head_to_tail"
    elif known and all(-np.pi + LAG_MARGIN < lag < -LAG_MARGIN for lag in known):
        direction = "tail_to_head"
    else:
        direction = "none"
    return {"direction": direction, "phase_lag_rad": lags, "frequency_hz": float(frequency),
            "amplitude_rad": [float(a) for a in amplitude]}
