"""The steering CPG (``[brain] kind = "cpg"``): the plugin against its NumPy twin, its inputs and
servos in closed form, and the steering law closing the loop on a light (real physics)."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.brain import BrainConfig, control_step_reference
from aquaevo.brain.reference import cpg_inputs_reference, servo_commands_reference, state_slices
from aquaevo.creature import ChainDesign, SharkDesign
from aquaevo.evaluate import evaluate, record
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.task.lights import motionless_genome
from aquaevo.task.world import build_spec

CPG = BrainConfig(kind="cpg")
SHARK = EpisodeSettings(creature=SharkDesign(), brain=CPG)


def _random_state(world, rng):
    model, data = world.model, mujoco.MjData(world.model)
    data.qpos[3:7] = rng.normal(size=4)
    data.qpos[3:7] /= np.linalg.norm(data.qpos[3:7])
    data.qpos[7:] = rng.uniform(-0.6, 0.6, model.nq - 7)
    data.qvel[:] = rng.normal(size=model.nv) * 3
    return model, data


def _settings(creature):
    if creature == "shark":
        return SHARK
    if creature == "flatfish":
        return EpisodeSettings(brain=CPG)
    # a co-evolved chain's brain: 10 servo slots, its 3 joints in the first, its fins in the last
    chain = ChainDesign(padded_brain=True, pectoral_fin=(0.08, 0.15),
                        bending=("lateral", "vertical", "lateral"))
    return EpisodeSettings(creature=chain, brain=CPG)


@pytest.mark.parametrize("creature", ["shark", "flatfish", "chain in slots"])
def test_cpg_control_step_and_servo_commands_equal_the_twin(rng, creature):
    settings = _settings(creature)
    world = build_world(settings)
    n = settings.creature.n_actuators
    slots = settings.creature.brain_slots
    assert world.layout.size == 6 * (slots[1] if slots else n) + 1
    sl = state_slices(n, world.layout.n_out)
    for _ in range(20):
        model, data = _random_state(world, rng)
        genome = rng.normal(size=world.layout.size)
        phase = rng.uniform(-10, 10, n)
        data.userdata[:] = genome
        st = data.plugin_state[world.brain_state]
        st[sl["phase"]] = phase
        mujoco.mj_forward(model, data)
        ref = control_step_reference(model, data, genome, CPG, world.layout, phase,
                                     list(world.sensor_sites), world.light,
                                     settings.physics.control_dt, slots=slots)
        for key in ("R", "Omega", "target", "phase_next"):
            np.testing.assert_allclose(st[sl[key]], ref[key], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(st[sl["out"]], ref["outputs"], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(st[sl["inputs"]], ref["inputs"], rtol=1e-12, atol=1e-12)
        assert np.all(np.abs(ref["feedforward"]) <= CPG.r_max)
        np.testing.assert_allclose(
            data.ctrl, servo_commands_reference(model, data, st[sl["target"]], CPG,
                                                feedforward=ref["feedforward"]),
            rtol=1e-12, atol=1e-12)


def test_cpg_inputs_are_the_lights_bearing_and_elevation():
    """u = bearing / pi (+z side positive, +-1 straight behind), v = elevation / (pi / 2), seen
    from the eyes' mean in the head's frame; at rest the head's frame is the world's."""
    world = build_world(SHARK)
    model, data = world.model, mujoco.MjData(world.model)
    mujoco.mj_forward(model, data)
    sites = list(world.sensor_sites)
    eye = data.site_xpos[sites].mean(axis=0)
    for offset, want in [((3, 0, 0), (0, 0)), ((0, 0, 2), (0.5, 0)), ((0, 0, -2), (-0.5, 0)),
                         ((-3, 0, 1e-9), (1, 0)), ((0, 2, 0), (0, 1)), ((2, -2, 0), (0, -0.5)),
                         ((2, 0, 2), (0.25, 0))]:
        got = cpg_inputs_reference(model, data, sites, eye + np.array(offset, float))
        np.testing.assert_allclose(got, want, atol=1e-9)


def _hold(genome_parts, settings=SHARK, seconds=2.0):
    world = build_world(settings)
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = np.concatenate(genome_parts)
    mujoco.mj_step(model, data, nstep=round(seconds / model.opt.timestep))
    return model, data


def test_cpg_offsets_hold_their_angles_and_the_oscillator_beats_at_its_frequency():
    """B alone: each joint settles at limit x tanh(B) (within 2 deg: a velocity servo's load
    offset); A alone: each joint beats at omega_max (tanh g + 1) / 2, its swing about
    limit x tanh(A) (the feed-forward speed keeps the servo in step)."""
    n = SHARK.creature.n_actuators
    b = np.array([0.3, -0.5, 0.2, 0.8, -0.4])
    model, data = _hold([np.zeros(n), b, np.zeros(3 * n), np.zeros(n + 1)])
    limits = np.radians([*SHARK.creature.joint_range, SHARK.creature.fin_range,
                         SHARK.creature.fin_range])
    q = [data.qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]] for i in range(n)]
    np.testing.assert_allclose(q, limits * np.tanh(b), atol=np.radians(2))
    # the oscillator: joint 3 of the body, g = 0.2 -> 1.099 Hz
    g = 0.2
    a = np.array([0.0, 0.0, 0.8, 0.0, 0.0])
    world = build_world(SHARK)
    genome = np.concatenate([a, np.zeros(4 * n), [g], np.zeros(n)])
    rec = record(genome, world=world)
    joint = rec.joint_angle[:, 2][120:]  # after 2 s
    f = np.fft.rfftfreq(joint.size, d=SHARK.physics.control_dt)
    peak = f[np.argmax(np.abs(np.fft.rfft(joint - joint.mean())))]
    want = CPG.omega_max * 0.5 * (np.tanh(g) + 1) / (2 * np.pi)
    assert abs(peak - want) <= f[1]
    swing = (joint.max() - joint.min()) / 2
    assert abs(swing - limits[2] * np.tanh(0.8)) <= 0.15 * limits[2] * np.tanh(0.8)


def test_cpg_motionless_genome_keeps_the_creature_at_rest():
    """All genes 0: every servo holds its joint at 0, where the body rests: it scores what a
    network commanded to be still scores (the multi-light fitness's reference)."""
    world = build_world(SHARK)
    zero = motionless_genome(world.layout)
    assert not zero.any()
    model, data = _hold([zero], seconds=3.0)
    assert np.abs(data.qpos[7:]).max() < 1e-6
    still = evaluate(zero[None], SHARK)[0]
    net = replace(SHARK, brain=BrainConfig(hidden=8, biases=True))
    want = evaluate(motionless_genome(build_world(net).layout)[None], net)[0]
    np.testing.assert_allclose(still, want, rtol=1e-6)


def _hand_set(ky, kp):
    """The shark's hand-set CPG genome: a travelling wave down the body, fins still, steering
    gains ky on the body's joints and kp on the fins."""
    n = SHARK.creature.n_actuators
    return np.concatenate([[0.6, 1.0, 1.4, 0.0, 0.0], np.zeros(n), [ky, ky, ky, 0, 0],
                           [0, 0, 0, kp, kp], np.zeros(n), [3.0], [0.0, -1.0, -2.0, 0.0, 0.0]])


def _steered(light_offset, ky, kp):
    """The hand-set CPG's closest approach (m) to a light."""
    genome = _hand_set(ky, kp)
    light = np.array(SHARK.task.start) + np.array(light_offset, float)
    world = build_world(SHARK)
    return float(record(genome, world=world, light=light).light_distance(light).min())


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_cpg_steering_gain_turns_the_shark_to_a_light_at_its_side(side):
    """A light 3 m square to one side: with the bearing gain the shark turns and reaches it (<=
    0.5 m), on either side; without it it swims past (> 1.5 m)."""
    assert _steered((0.0, 0.0, 3.0 * side), 1.5, 2.0) <= 0.5
    assert _steered((0.0, 0.0, 3.0 * side), 0.0, 2.0) > 1.5


@pytest.mark.parametrize("up", [1.0, -1.0])
def test_cpg_elevation_gain_on_the_fins_takes_the_shark_up_or_down(up):
    """A light 3 m ahead and 1 m above or below: the fins' elevation gain pitches the shark to it
    (<= 0.5 m); with the fins held level it passes under or over it (> 0.8 m)."""
    assert _steered((3.0, 1.0 * up, 0.0), 1.5, 2.0) <= 0.5
    assert _steered((3.0, 1.0 * up, 0.0), 1.5, 0.0) > 0.8


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"kind": "snn"}, "brain.kind must be one of network, cpg, got 'snn'"),
    ({"kind": "cpg", "hidden": 8}, "brain.kind = 'cpg' has no network"),
    ({"kind": "cpg", "biases": True}, "brain.kind = 'cpg' has no network"),
    ({"kind": "cpg", "position_servos": ("m1",)}, "brain.kind = 'cpg' has no network"),
])
def test_bad_cpg_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BrainConfig(**kwargs)


def test_the_cpg_has_no_network_for_an_external_agent():
    with pytest.raises(ValueError, match="brain.kind = 'cpg'.*Gymnasium"):
        build_spec(SHARK, external=True)


def test_cpg_is_deterministic_over_many_lights():
    """A population on several lights: the same fitness twice, bit for bit."""
    settings = replace(SHARK, task=TaskSettings(n_lights=2, resample_lights=False))
    rng = np.random.default_rng(5)
    genomes = rng.normal(size=(3, build_world(SHARK).layout.size))
    first = evaluate(genomes, settings)
    np.testing.assert_array_equal(first, evaluate(genomes, settings))
    assert np.all(np.isfinite(first))


def test_validate_measures_the_cpg_servos_against_their_commanded_speeds():
    """aquaevo validate's joint-speed check: a CPG servo's target is an angle, so its joints are
    held to the speeds it is commanded at each physics step (against the angles, the hand-set
    swim's joints would read as 20 times too fast)."""
    from aquaevo.tools.gait import SPEED_TOL, joint_speed_excess

    short = replace(SHARK, task=replace(SHARK.task, steps=240))
    assert joint_speed_excess(short, _hand_set(1.5, 2.0)) <= SPEED_TOL
