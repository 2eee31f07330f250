"""The quantitative analysis of swimming: closed-form answers on recordings whose motion is known,
then the measures of real episodes of every built-in creature."""

import math

import numpy as np
import pytest

from aquaevo.creature import EelDesign, FishDesign, FlatfishDesign
from aquaevo.evaluate import Recording, record
from aquaevo.measure.analysis import analyze
from aquaevo.measure.swimming import steady_window, swimming_measures
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.tools.gait import random_genomes

DT = 1 / 60


def synthetic(model, *, U=0.4, f=1.3, A=0.25, k=4.0, power=3.0, mass=10.8, T=901,
              light=(50.0, 5.0, 0.0), anchors=(0.30, 0.55, 0.77), reach_at=None):
    """A recording of a creature that moves its centre of mass at U along +x, beats its tail
    tip sinusoidally across that direction (peak-to-peak A at f Hz), bends its joints in a wave
    of wavenumber k (rad/m) along the body, and spends ``power`` W of positive work."""
    t = np.arange(T) * DT
    com = np.stack([U * t, np.full(T, 5.0), np.zeros(T)], axis=1)
    tip = com + np.stack([np.full(T, -0.6), 0.01 * np.sin(2 * np.pi * f * t),  # a little heave
                          A / 2 * np.sin(2 * np.pi * f * t)], axis=1)
    angles = 0.3 * np.sin(2 * np.pi * f * t[:, None] - k * np.array(anchors)[None, :])
    sensors = np.repeat(com[:, None, :], 2, axis=1)
    if reach_at is not None:  # the light is reached (within a body length) at that time
        light = (U * reach_at + 0.97, 5.0, 0.0)
    n = len(anchors)
    zeros = np.zeros((T, n))
    rec = Recording(time=t, body_pos=np.zeros((T, 4, 3)), body_quat=np.zeros((T, 4, 4)),
                    sensor_pos=sensors, joint_angle=angles, joint_speed=zeros, target=zeros,
                    R=zeros, Omega=zeros, command=zeros, fitness=1.0, diverged=False,
                    body_names=("seg0", "seg1", "seg2", "seg3"), com=com, tip=tip,
                    positive_work=power * t, mass=mass)
    return rec, np.array(light)


@pytest.fixture(scope="module")
def flatfish_model():
    return build_world(EpisodeSettings()).model


def test_closed_form_speed_strouhal_slip_and_cost(flatfish_model):
    U, f, A, k, P, m = 0.4, 1.3, 0.25, 4.0, 3.0, 10.8
    rec, light = synthetic(flatfish_model, U=U, f=f, A=A, k=k, power=P, mass=m)
    out = swimming_measures(rec, flatfish_model, light, "seg0", DT)
    assert out["body_length_m"] == pytest.approx(0.97, rel=1e-12)
    assert out["steady_window_s"] == [pytest.approx(2.0), pytest.approx(15.0)]
    assert out["body_lengths_per_s"] == pytest.approx(U / 0.97, rel=1e-9)
    assert out["beat_frequency_hz"] == pytest.approx(f, rel=1e-3)
    # the major axis of the beat takes the heave (in phase) with the sway; the estimator is
    # exact to the leakage of a window of 16.9 beats
    peak_to_peak = 2 * math.hypot(A / 2, 0.01)
    assert out["tail_amplitude_m"] == pytest.approx(peak_to_peak, rel=2e-3)
    assert out["strouhal"] == pytest.approx(f * peak_to_peak / U, rel=5e-3)
    # the body wave runs head to tail at V = 2 pi f / k
    assert out["slip_ratio"] == pytest.approx(U / (2 * np.pi * f / k), rel=5e-3)
    assert out["cost_of_transport"] == pytest.approx(P / (m * U), rel=1e-9)


def test_a_wave_from_tail_to_head_has_a_negative_slip_and_a_standing_one_none(flatfish_model):
    rec, light = synthetic(flatfish_model, k=-4.0)
    out = swimming_measures(rec, flatfish_model, light, "seg0", DT)
    assert out["slip_ratio"] == pytest.approx(-0.4 / (2 * np.pi * 1.3 / 4.0), rel=5e-3)
    rec, light = synthetic(flatfish_model, k=0.0)  # every joint in phase: no travelling wave
    assert swimming_measures(rec, flatfish_model, light, "seg0", DT)["slip_ratio"] is None


def test_the_window_ends_within_a_body_length_of_the_light(flatfish_model):
    rec, light = synthetic(flatfish_model, reach_at=9.0)
    i0, i1 = steady_window(rec, light, 0.97)
    assert rec.time[i0] == pytest.approx(2.0) and rec.time[i1] == pytest.approx(9.0, abs=DT)
    out = swimming_measures(rec, flatfish_model, light, "seg0", DT)
    assert out["steady_window_s"][1] == pytest.approx(9.0, abs=DT)
    assert out["body_lengths_per_s"] == pytest.approx(0.4 / 0.97, rel=1e-9)
    # a creature that barely moves has a speed but no Strouhal number or cost of transport
    rec, light = synthetic(flatfish_model, U=0.005)
    out = swimming_measures(rec, flatfish_model, light, "seg0", DT)
    assert out["body_lengths_per_s"] == pytest.approx(0.005 / 0.97, rel=1e-9)
    assert out["strouhal"] is None and out["cost_of_transport"] is None


@pytest.mark.parametrize("creature", [FlatfishDesign(), EelDesign(), FishDesign()],
                         ids=["flatfish", "eel", "fish"])
def test_real_episodes_of_every_creature(creature):
    settings = EpisodeSettings(creature=creature, task=TaskSettings(steps=240))
    genome = random_genomes(settings, 1, seed=5)[0]
    rec = record(genome, settings)
    world = build_world(settings)
    # the recorded work is the servos' positive work, step by step
    assert np.all(np.diff(rec.positive_work) >= 0) and rec.positive_work[-1] > 0
    assert rec.mass == pytest.approx(world.model.body_mass.sum(), rel=1e-12)
    # the tail tip sits one body length behind the head's front at rest
    assert np.linalg.norm(rec.tip[0] - rec.sensor_pos[0].mean(axis=0)) < creature.length
    out = analyze(genome, settings)
    assert out["creature"] == creature.kind
    assert out["body_length_m"] == pytest.approx(creature.length, rel=1e-9)
    for key in ("body_lengths_per_s", "beat_frequency_hz", "strouhal", "slip_ratio",
                "cost_of_transport", "tail_amplitude_m"):
        assert key in out
        assert out[key] is None or math.isfinite(out[key])
    assert out["body_lengths_per_s"] is not None and out["body_lengths_per_s"] >= 0


def test_a_slow_swing_of_the_whole_body_is_not_the_tail_beat(flatfish_model):
    """A tail that also swings 0.6 m at 0.1 Hz (a porpoising body) still beats at f."""
    rec, light = synthetic(flatfish_model)
    slow = 0.3 * np.sin(2 * np.pi * 0.11 * rec.time)
    tip = rec.tip.copy()
    tip[:, 2] += slow
    from dataclasses import replace

    out = swimming_measures(replace(rec, tip=tip), flatfish_model, light, "seg0", DT)
    assert out["beat_frequency_hz"] == pytest.approx(1.3, rel=3e-3)  # the swing's leakage
    assert out["tail_amplitude_m"] == pytest.approx(2 * math.hypot(0.125, 0.01), rel=2e-3)
