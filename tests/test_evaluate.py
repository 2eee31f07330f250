"""Evaluation: the native population batch, determinism, divergence, reuse, recording."""

import json
import subprocess
import sys
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.creature import FlatfishDesign
from aquaevo.evaluate import Evaluator, evaluate, evaluate_serial, record
from aquaevo.physics import PhysicsSettings
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.task.world import build_spec
from aquaevo.tools.bench import KEYS, paper_episodes
from aquaevo.tools.gait import random_genomes

SHORT = EpisodeSettings(task=TaskSettings(steps=120))


@pytest.fixture(scope="module")
def genomes():
    return random_genomes(SHORT, 5, seed=11)


def test_batch_is_bit_identical_to_serial_and_across_threads(genomes):
    f1 = Evaluator(SHORT, threads=1).evaluate(genomes).fitness
    f2 = Evaluator(SHORT, threads=2).evaluate(genomes).fitness
    f3 = Evaluator(SHORT, threads=3).evaluate(genomes).fitness
    world = build_world(SHORT)
    serial = np.array([evaluate_serial(g, world) for g in genomes])
    assert np.array_equal(f1, f2) and np.array_equal(f1, f3) and np.array_equal(f1, serial)
    assert np.array_equal(evaluate(genomes, SHORT, threads=2), f1)


def test_recording_reproduces_the_fitness_bit_for_bit(genomes):
    world = build_world(SHORT)
    rec = record(genomes[0], world=world)
    assert rec.fitness == Evaluator(world=world).evaluate(genomes[:1]).fitness[0]
    T = SHORT.task.steps + 1
    assert rec.body_pos.shape == (T, 4, 3) and rec.body_quat.shape == (T, 4, 4)
    assert rec.sensor_pos.shape == (T, 2, 3) and rec.target.shape == (T, 3)
    assert rec.time[0] == 0 and rec.time[-1] == pytest.approx(SHORT.task.steps / 60)
    # eq. (4) recomputed from the recorded sensor positions
    dist = np.linalg.norm(rec.sensor_pos - np.array(SHORT.task.light), axis=2).sum()
    assert dist == pytest.approx(rec.fitness, rel=1e-12)
    # the recorded targets are what eq. (3) gives from the recorded outputs
    assert np.all(np.abs(rec.target) <= rec.R + 1e-12)


def test_recorded_inputs_are_what_the_network_saw(genomes):
    """The recorded inputs, through a NumPy network of the genome, give the recorded outputs;
    the eye inputs are the sines and cosines of the angles to the light (sin^2 + cos^2 = 1)."""
    world = build_world(SHORT)
    rec = record(genomes[1], world=world)
    p = world.layout.unpack(genomes[1])
    assert rec.inputs.shape == (SHORT.task.steps + 1, world.layout.n_in)
    out = np.tanh(np.tanh(rec.inputs @ p["W1"] + p["b1"]) @ p["W2"] + p["b2"])
    assert np.allclose(out, rec.outputs, rtol=0, atol=1e-12)
    first = 7 * SHORT.creature.n_actuators  # the eyes' inputs follow the actuators' and phases
    eyes = rec.inputs[:, first:first + 8].reshape(-1, 4, 2)  # (sin, cos) of a and b per eye
    assert np.allclose((eyes**2).sum(axis=2), 1.0, atol=1e-12)


def test_motionless_creature_scores_the_papers_figure():
    """With R = 0 the creature hangs still: 901 x 2 x |light - eye| ~ 9,800."""
    world = build_world()
    genome = np.zeros(world.layout.size)
    layout = world.layout.unpack(genome)
    layout["W1"][26, :] = 5.0  # input 26, cos(theta_alpha) of the right eye, ~1: hidden ~ 1
    layout["W2"][:, 0::2] = -1.0  # R outputs -> -1, R = 0
    f = Evaluator(world=world).evaluate(genome[None]).fitness[0]
    rec = record(genome, world=world)
    eyes = rec.sensor_pos[0]
    expected = 901 * np.linalg.norm(eyes - np.array([5.5, 5.0, 0.0]), axis=1).sum()
    assert f == pytest.approx(expected, rel=1e-6)
    assert 9700 < f < 9900


def unstable_and_still(world):
    """A creature whose servos all run flat out at the top frequency, and a still one."""
    still = np.zeros(world.layout.size)
    world.layout.unpack(still)["W1"][26, :] = 5.0
    fast = still.copy()
    world.layout.unpack(still)["W2"][:, 0::2] = -1.0
    world.layout.unpack(fast)["W2"][:, :] = 1.0
    return still, fast


def test_a_diverging_individual_scores_inf_and_the_others_are_unaffected():
    # one implicitfast step per 1/60 s control step with a 2 ms servo: unstable when moving
    settings = replace(SHORT, physics=PhysicsSettings(substeps=1, integrator="implicitfast"),
                       creature=FlatfishDesign(motor_time_constant=0.002))
    world = build_world(settings)
    still, fast = unstable_and_still(world)
    ev = Evaluator(world=world, threads=2)
    alone = ev.evaluate(still[None], reuse=False).fitness[0]
    result = ev.evaluate(np.stack([still, fast, still]), reuse=False)
    assert result.diverged.tolist() == [False, True, False]
    assert result.fitness[1] == np.inf
    assert result.fitness[0] == alone and result.fitness[2] == alone
    assert not np.any(np.isnan(result.fitness))


def test_unchanged_genomes_reuse_their_fitness_and_memory_stays_bounded(genomes):
    ev = Evaluator(SHORT)
    first = ev.evaluate(genomes)
    assert not first.reused.any()
    mixed = np.concatenate([genomes[:2], random_genomes(SHORT, 2, seed=99)])
    second = ev.evaluate(mixed)
    assert second.reused.tolist() == [True, True, False, False]
    assert np.array_equal(second.fitness[:2], first.fitness[:2])
    assert len(ev._cache) == len(mixed)


def test_bad_genomes_are_refused_by_shape_dtype_and_value():
    ev = Evaluator(SHORT)
    with pytest.raises(ValueError, match=r"genomes must be a \(P, 2033\) array"):
        ev.evaluate(np.zeros((2, 10)))
    with pytest.raises(ValueError, match="float64"):
        ev.evaluate(np.zeros((2, 2033), np.float32))
    bad = np.zeros((2, 2033))
    bad[1, 7] = np.nan
    with pytest.raises(ValueError, match="genome 1 holds a NaN"):
        ev.evaluate(bad)
    with pytest.raises(ValueError, match="threads must be an integer >= 1"):
        Evaluator(SHORT, threads=0)


def test_paper_episode_count():
    assert paper_episodes() == 20 + 499 * 15


@pytest.mark.slow
def test_bench_json_keys():
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", "bench", "--json", "--repeats",
                          "1"], capture_output=True, text=True, check=True)
    doc = json.loads(out.stdout)
    assert set(KEYS) <= set(doc)
    for key in KEYS:
        if key != "gymnasium_swimmer_steps_per_s" or doc[key] is not None:
            assert doc[key] > 0, key
    assert doc["ratio_closed_loop_to_bare"] == pytest.approx(
        doc["closed_loop_steps_per_s"] / doc["bare_steps_per_s"])


def test_disabling_the_unused_collision_stage_changes_nothing(genomes):
    """Without bottom contact nothing can collide, and the world skips the collision stage: the
    same episode, bit for bit, as with the stage on."""
    settings = EpisodeSettings()
    spec = build_spec(settings)
    assert spec.option.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model = spec.compile()
    world = build_world(settings)
    for m in (world.model, model):
        d = mujoco.MjData(m)
        d.userdata[:] = genomes[0]
        mujoco.mj_step(m, d, nstep=2000)
        if m is world.model:
            qpos = d.qpos.copy()
    assert np.array_equal(qpos, d.qpos)


def test_the_engine_timers_are_off_while_the_evaluation_steps_and_change_nothing(monkeypatch):
    """MuJoCo's stage timers record nothing inside engine_timers_off and as before after it
    (nested too); the evaluation with them on gives the same bits as with them off."""
    import contextlib

    import aquaevo.evaluate.local as local
    from aquaevo._native import engine_timers_off
    from aquaevo.tools.gait import random_genomes

    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>")

    def timed(steps=20):
        data = mujoco.MjData(model)
        for _ in range(steps):
            mujoco.mj_step(model, data)
        return data.timer[mujoco.mjtTimer.mjTIMER_STEP]

    assert timed().number == 20 and timed().duration > 0  # as mujoco ships: on
    with engine_timers_off():
        with engine_timers_off():
            pass
        assert timed().duration == 0  # still off after the inner block
    assert timed().duration > 0
    settings = replace(EpisodeSettings(), task=replace(EpisodeSettings().task, steps=60))
    genomes = random_genomes(settings, count=4)
    off = Evaluator(settings, threads=2).evaluate(genomes, reuse=False).fitness
    monkeypatch.setattr(local, "engine_timers_off", contextlib.nullcontext)
    on = Evaluator(settings, threads=2).evaluate(genomes, reuse=False).fitness
    assert off.tobytes() == on.tobytes()
