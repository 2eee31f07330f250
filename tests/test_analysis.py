"""`aquaevo analyze`: the wave measure on synthetic travelling waves, and the measures' contract."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from aquaevo.creature import RayDesign
from aquaevo.evaluate import record
from aquaevo.experiment.rundir import load_elite, saved_settings
from aquaevo.measure.analysis import analyze, largest_angle_over_limit, output_amplitude
from aquaevo.measure.signals import travelling_wave
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.tools.gait import random_genomes

from conftest import small_run_config

DT = 1 / 60
T = np.arange(901) * DT


def wave(lag, freq=1.3, amps=(0.6, 0.5, 0.4), phase0=0.7, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    cols = [a * np.sin(2 * np.pi * freq * T - i * lag + phase0) + 0.2 * i
            for i, a in enumerate(amps)]
    return np.stack(cols, axis=1) + noise * rng.normal(size=(len(T), len(amps)))


@pytest.mark.parametrize("lag", [0.4, 1.0, 2.5])
def test_head_to_tail_wave_of_known_lag(lag):
    w = travelling_wave(wave(lag), DT)
    assert w["direction"] == "head_to_tail"
    np.testing.assert_allclose(w["phase_lag_rad"], [lag, lag], atol=0.02)
    assert w["frequency_hz"] == pytest.approx(1.3, abs=0.002)
    np.testing.assert_allclose(w["amplitude_rad"], [0.6, 0.5, 0.4], rtol=0.02)


@pytest.mark.parametrize("lag", [-0.5, -1.8])
def test_tail_to_head_wave(lag):
    w = travelling_wave(wave(lag, freq=0.8), DT)
    assert w["direction"] == "tail_to_head"
    np.testing.assert_allclose(w["phase_lag_rad"], [lag, lag], atol=0.02)
    assert w["frequency_hz"] == pytest.approx(0.8, abs=0.002)


def test_standing_and_antiphase_waves_have_no_direction():
    assert travelling_wave(wave(0.0), DT)["direction"] == "none"
    assert travelling_wave(wave(np.pi), DT)["direction"] == "none"
    mixed = wave(0.8)
    mixed[:, 2] = 0.4 * np.sin(2 * np.pi * 1.3 * T + 0.7)  # back in phase with joint 0:
    # lags +0.8 then -0.8, mixed signs
    assert travelling_wave(mixed, DT)["direction"] == "none"


def test_noise_and_a_silent_rear_joint():
    w = travelling_wave(wave(1.1, noise=0.05), DT)
    assert w["direction"] == "head_to_tail"
    np.testing.assert_allclose(w["phase_lag_rad"], [1.1, 1.1], atol=0.05)
    silent = travelling_wave(wave(1.1, amps=(0.6, 0.5, 0.0)), DT)
    assert silent["phase_lag_rad"][1] is None  # the rear joint does not move: no lag
    assert silent["direction"] == "head_to_tail"
    assert silent["amplitude_rad"][2] < 1e-9
    # a front joint that barely moves (3 degrees beside 40-50) in anti-phase is noise, not wave
    weak = wave(1.2, amps=(0.06, 0.7, 0.85))
    weak[:, 0] = 0.06 * np.sin(2 * np.pi * 1.3 * T + 0.7 + np.pi)
    w = travelling_wave(weak, DT)
    assert w["phase_lag_rad"][0] is None and w["phase_lag_rad"][1] == pytest.approx(1.2, abs=0.02)
    assert w["direction"] == "head_to_tail"
    # but a real anti-phase front joint does decide it
    strong = weak.copy()
    strong[:, 0] *= 10
    assert travelling_wave(strong, DT)["direction"] == "none"


def test_output_amplitude_of_a_sinusoid_is_its_amplitude():
    cmd = np.stack([3.0 * np.sin(2 * np.pi * 1.5 * T), 0.0 * T], axis=1)
    np.testing.assert_allclose(output_amplitude(cmd), [3.0, 0.0], atol=0.01)


@pytest.mark.slow
def test_analyze_cli_contract(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(small_run_config())
    subprocess.run([sys.executable, "-m", "aquaevo.cli", "evolve", "--config", cfg, "--out",
                    tmp_path / "r", "--quiet"], check=True)
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", "analyze", tmp_path / "r",
                          "--json"], capture_output=True, text=True, check=True)
    doc = json.loads(out.stdout)
    for key in ("fitness", "motionless_fitness", "min_distance_m", "final_distance_m",
                "speed_to_light_mps", "fitness_half_dt", "fitness_quarter_dt",
                "timestep_converged", "largest_angle_over_limit", "rear_to_front_activity",
                "wave"):
        assert key in doc, key
    # the criterion: both refinements within 3 % of f(dt)
    changes = [abs(doc[k] - doc["fitness"]) / doc["fitness"]
               for k in ("fitness_half_dt", "fitness_quarter_dt")]
    assert doc["timestep_converged"] == (max(changes) <= 0.03)
    assert set(doc["wave"]) == {"direction", "phase_lag_rad", "frequency_hz", "amplitude_rad"}
    assert doc["wave"]["direction"] in ("head_to_tail", "tail_to_head", "none")
    assert len(doc["wave"]["phase_lag_rad"]) == 2 and len(doc["wave"]["amplitude_rad"]) == 3
    with np.load(tmp_path / "r" / "elite.npz") as z:
        assert doc["fitness"] == float(z["fitness"])  # the same code path, bit for bit
    assert doc["min_distance_m"] <= doc["final_distance_m"]
    settings = saved_settings(tmp_path / "r").episode
    rec = record(load_elite(tmp_path / "r", settings.layout.size)[0], settings)
    assert doc["largest_angle_over_limit"] == pytest.approx(
        np.abs(rec.joint_angle).max() / np.radians(60), rel=1e-12)
    assert 0 < doc["motionless_fitness"] < 2 * 121 * 5.5
    text = subprocess.run([sys.executable, "-m", "aquaevo.cli", "analyze", tmp_path / "r"],
                          capture_output=True, text=True, check=True).stdout
    assert "wave" in text and "motionless" in text


def test_the_passive_rays_wave_is_its_left_fins_two_hinges():
    """The passive ray has one servo per fin (the flap): its wave is measured on the left fin's
    flap and sprung bend (the recording's wave_angle, the creature's wave_joints), not on the
    servos alone; its rear/front activity, which compares two servos, is null."""
    settings = EpisodeSettings(creature=RayDesign(bend="passive"), task=TaskSettings(steps=240))
    genome = random_genomes(settings, 1, seed=3)[0]
    rec = record(genome, settings)
    assert rec.joint_angle.shape[1] == 2 and rec.wave_angle.shape == (241, 2)
    model = build_world(settings).model
    assert model.actuator_trnid[0, 0] == model.joint("j_flap_left").id
    np.testing.assert_array_equal(rec.wave_angle[:, 0], rec.joint_angle[:, 0])
    assert np.ptp(rec.wave_angle[:, 1]) > 0.01  # the sprung bend moves, no servo drives it
    doc = analyze(genome, settings)
    assert doc["wave"] == travelling_wave(rec.wave_angle, settings.physics.control_dt)
    assert len(doc["wave"]["amplitude_rad"]) == 2
    assert doc["rear_to_front_activity"] is None
    assert doc["fitness"] == rec.fitness
    # the stops it is measured against: the flaps' and the sprung bends' (40 deg each)
    assert doc["largest_angle_over_limit"] == pytest.approx(max(
        np.abs(rec.joint_angle).max(), np.abs(rec.wave_angle).max()) / np.radians(40), rel=1e-12)
    past = replace(rec, wave_angle=np.full_like(rec.wave_angle, 0.9))  # a bend past its stop
    wave_joints = [model.joint(n).id for n in settings.creature.wave_joints]
    assert largest_angle_over_limit(past, model, wave_joints) == pytest.approx(
        0.9 / np.radians(40), rel=1e-12)


def test_a_chain_with_a_sprung_joint_measures_its_wave_on_every_body_hinge():
    """A chain whose middle joint is a spring (joint_spring): its wave is measured on its three
    body hinges (wave_angle), the sprung one included, which the water moves without a servo."""
    from aquaevo.creature import ChainDesign

    chain = ChainDesign(joint_spring=(0.0, 3.0, 0.0))
    settings = EpisodeSettings(creature=chain, task=TaskSettings(steps=240))
    genome = random_genomes(settings, 1, seed=4)[0]
    rec = record(genome, settings)
    assert rec.joint_angle.shape[1] == 2 and rec.wave_angle.shape == (241, 3)
    np.testing.assert_array_equal(rec.wave_angle[:, [0, 2]], rec.joint_angle)
    assert np.ptp(rec.wave_angle[:, 1]) > 0.01  # the spring moves, no servo drives it
    doc = analyze(genome, settings)
    assert doc["wave"] == travelling_wave(rec.wave_angle, settings.physics.control_dt)
    assert len(doc["wave"]["amplitude_rad"]) == 3 and doc["fitness"] == rec.fitness
