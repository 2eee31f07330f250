"""The measures of docs/howto/phototaxis.md: success by azimuth and elevation, the turn towards the
light, and which sensor input drives which actuator (closed-form cases and finite differences)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from aquaevo.brain.config import BrainConfig
from aquaevo.evaluate import record
from aquaevo.measure.phototaxis import (
    light_angles,
    pitching,
    sensor_drive,
    steering,
    success_by,
)
from aquaevo.task import EpisodeSettings, build_world
from aquaevo.tools.gait import random_genomes

START = np.array([0.0, 5.0, 0.0])


def light_at(az_deg, el_deg, d=3.0):
    az, el = math.radians(az_deg), math.radians(el_deg)
    return START + d * np.array([math.cos(el) * math.cos(az), math.sin(el),
                                 math.cos(el) * math.sin(az)])


def test_light_angles_and_bins():
    assert light_angles(light_at(90, 20), START) == pytest.approx((90, 20, 3))
    assert light_angles(light_at(-135, -30), START) == pytest.approx((-135, -30, 3))
    assert light_angles(light_at(180, 0), START)[0] == pytest.approx(-180)  # [-180, 180)
    lights = [{"position": light_at(a, e).tolist(), "reached": r}
              for a, e, r in [(5, 25, True), (10, -5, False), (100, 29, True), (-170, 30, False)]]
    by_az = success_by(lights, START, "azimuth")
    assert [(b["lo"], b["n"], b["reached"]) for b in by_az if b["n"]] == \
        [(-180, 1, 0), (0, 2, 1), (90, 1, 1)]
    assert sum(b["n"] for b in by_az) == 4 and by_az[4]["rate"] == 0.5
    by_el = success_by(lights, START, "elevation")
    assert [b["n"] for b in by_el] == [0, 0, 1, 0, 0, 3]  # 30 itself falls in the last bin
    assert by_el[-1]["rate"] == pytest.approx(2 / 3) and by_el[0]["rate"] is None


def turning(rate_rad_s, light, steps=300, dt=1 / 60, radius=0.0):
    """A head turning about the vertical at a constant rate (quaternion about +y), its eyes at
    its centre, one joint bent by 0.1 sin(bearing)."""
    t = np.arange(steps + 1) * dt
    theta = rate_rad_s * t
    quat = np.stack([np.cos(theta / 2), 0 * t, np.sin(theta / 2), 0 * t], axis=1)
    eyes = np.repeat(START[None, None], steps + 1, axis=0).repeat(2, axis=1)
    heading = np.arctan2(-np.sin(theta), np.cos(theta))  # +y rotation turns x towards -z
    bearing = np.arctan2(light[2] - START[2], light[0] - START[0]) - heading
    return SimpleNamespace(time=t, body_quat=quat[:, None], sensor_pos=eyes,
                           joint_angle=0.1 * np.sin(bearing)[:, None],
                           Omega=np.zeros((steps + 1, 1)))


def test_steering_measures_a_known_turn():
    light = light_at(60, 0)
    rec = turning(-0.5, light)  # turning towards +z at 0.5 rad/s: towards the light at first
    out = steering(rec, light)
    # the turn rate is constant: slope 0 once the bearing varies; share towards = while the
    # bearing stays positive (the light passes the heading after 60 deg / 28.6 deg/s = 2.1 s)
    assert out["turn_gain_deg_s"] == pytest.approx(0.0, abs=1e-9)
    # measured from t = 0.25 s to 4.75 s (half a window at each end): towards while the bearing
    # is above 15 deg (until 45 deg / 0.5 rad/s = 1.571 s), away once below -15 deg (from
    # 75 deg / 0.5 rad/s = 2.618 s)
    towards, away = math.radians(45) / 0.5 - 0.25, 4.75 - math.radians(75) / 0.5
    assert out["towards_share"] == pytest.approx(towards / (towards + away), abs=0.01)
    assert out["bend_gain_rad"] == pytest.approx([0.1], rel=1e-2)  # the joint follows sin(bearing)


def test_steering_measures_a_turn_proportional_to_the_bearing():
    """A head whose turn rate is k sin(bearing) towards a far light: the bearing decays as
    tan(b / 2) = tan(b0 / 2) exp(-k t), and the measured gain is k (in deg/s)."""
    k, b0, dt, steps = 0.5, math.radians(150), 1 / 60, 600
    t = np.arange(steps + 1) * dt
    b = 2 * np.arctan(math.tan(b0 / 2) * np.exp(-k * t))
    light = START + np.array([0.0, 0.0, 1e6])  # far on the right: its direction stays +z
    heading = math.pi / 2 - b
    theta = -heading  # a rotation by theta about +y heads the x axis at -theta
    quat = np.stack([np.cos(theta / 2), 0 * t, np.sin(theta / 2), 0 * t], axis=1)
    eyes = np.repeat(START[None, None], steps + 1, axis=0).repeat(2, axis=1)
    rec = SimpleNamespace(time=t, body_quat=quat[:, None], sensor_pos=eyes,
                          joint_angle=np.zeros((steps + 1, 1)), Omega=np.full((steps + 1, 1), 0.0))
    out = steering(rec, light)
    assert out["turn_gain_deg_s"] == pytest.approx(math.degrees(k), rel=0.03)
    assert out["towards_share"] == 1.0
    mirrored = SimpleNamespace(**{**vars(rec), "body_quat": quat[:, None] * [1, 1, -1, 1]})
    away = steering(mirrored, START + np.array([0.0, 0.0, -1e6]))  # the same turn, mirrored
    assert away["turn_gain_deg_s"] == pytest.approx(math.degrees(k), rel=0.03)


def test_pitching_measures_a_pitch_proportional_to_the_elevation_bearing():
    """A head pitching (about +z: the nose up) at k sin(b) towards a far light 60 deg above the
    horizon, b its elevation less the pitch: tan(b / 2) = tan(b0 / 2) exp(-k t), and the measured
    gain is k (deg/s); a joint bent by 0.2 sin(b) has the gain 0.2 rad. Mirrored (the light
    below, the nose going down), the same."""
    k, dt, steps = 0.4, 1 / 60, 600
    t = np.arange(steps + 1) * dt
    b = 2 * np.arctan(math.tan(math.radians(60) / 2) * np.exp(-k * t))
    eyes = np.repeat(START[None, None], steps + 1, axis=0).repeat(2, axis=1)
    for sign in (1, -1):
        pitch = sign * (math.radians(60) - b)
        quat = np.stack([np.cos(pitch / 2), 0 * t, 0 * t, np.sin(pitch / 2)], axis=1)
        rec = SimpleNamespace(time=t, body_quat=quat[:, None], sensor_pos=eyes,
                              joint_angle=(0.2 * sign * np.sin(b))[:, None],
                              Omega=np.zeros((steps + 1, 1)))
        light = START + 1e6 * np.array([0.5, sign * math.sqrt(3) / 2, 0.0])
        out = pitching(rec, light)
        assert out["pitch_gain_deg_s"] == pytest.approx(math.degrees(k), rel=0.03)
        assert out["towards_share"] == 1.0
        assert out["bend_gain_rad"] == pytest.approx([0.2], rel=0.03)
        # seen from above the light stays dead ahead: no bearing to turn on
        assert steering(rec, light)["turn_gain_deg_s"] is None


def test_steering_sign_turning_away():
    light = light_at(-90, 0)  # on the left (-z); turning right (towards +z) goes away from it
    out = steering(turning(-0.2, light, steps=120), light)
    assert out["towards_share"] == 0.0


def test_sensor_drive_is_the_networks_derivative():
    s = EpisodeSettings()
    world = build_world(s)
    genome = random_genomes(world, 1, np.random.default_rng(3))[0]
    x = np.random.default_rng(4).uniform(-1, 1, (5, world.layout.n_in))
    cfg = BrainConfig()
    jac = sensor_drive(genome, world.layout, x, cfg.r_max, cfg.omega_max)
    p = world.layout.unpack(genome)

    def mapped(x):
        out = np.tanh(np.tanh(x @ p["W1"] + p["b1"]) @ p["W2"] + p["b2"])
        return np.where(np.arange(6) % 2 == 0, cfg.r_max, cfg.omega_max) * (out + 1) / 2

    eps = 1e-6
    fd = np.zeros_like(jac)
    for j in range(world.layout.n_in):
        d = np.zeros(world.layout.n_in)
        d[j] = eps
        fd[:, j] = ((mapped(x + d) - mapped(x - d)) / (2 * eps)).mean(axis=0)
    assert np.allclose(jac, fd, rtol=1e-6, atol=1e-7)


def test_a_motionless_creature_does_not_turn():
    from aquaevo.task.lights import motionless_genome

    world = build_world(EpisodeSettings())
    light = light_at(90, 0)
    rec = record(motionless_genome(world.layout), world=world, light=light)
    out = steering(rec, light)
    assert abs(out["turn_gain_deg_s"]) < 1e-6 and max(map(abs, out["bend_gain_rad"])) < 1e-6
