"""The native controller (plugin aquaevo.brain) against its NumPy twin, and its manners."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.brain import BrainConfig, control_step_reference
from aquaevo.brain.reference import servo_commands_reference, state_slices
from aquaevo.task import EpisodeSettings, build_world
from aquaevo.task.world import build_spec
from aquaevo.tools.gait import random_genomes

SETTINGS = EpisodeSettings()


def random_state(world, rng):
    """A world mid-episode: random pose, joint angles and velocities, genome in userdata."""
    model, data = world.model, mujoco.MjData(world.model)
    data.qpos[3:7] = rng.normal(size=4)
    data.qpos[3:7] /= np.linalg.norm(data.qpos[3:7])
    data.qpos[7:] = rng.uniform(-1, 1, model.nq - 7)
    data.qvel[:] = rng.normal(size=model.nv) * 3
    return model, data


def control_step_against_twin(world, settings, brain, rng, sl, n, **twin):
    """One random state, genome and phase: the plugin's control step, checked against the NumPy
    twin's R, Omega, target and next phase (1e-12); returns (model, data, state, twin's)."""
    model, data = random_state(world, rng)
    genome = rng.normal(size=world.layout.size) * 0.5
    phase = rng.uniform(-10, 10, n)
    data.userdata[:] = genome
    data.plugin_state[world.brain_state][sl["phase"]] = phase
    mujoco.mj_forward(model, data)
    ref = control_step_reference(model, data, genome, brain, world.layout, phase,
                                 list(world.sensor_sites), world.light,
                                 settings.physics.control_dt, **twin)
    st = data.plugin_state[world.brain_state]
    for key in ("R", "Omega", "target", "phase_next"):
        np.testing.assert_allclose(st[sl[key]], ref[key], rtol=1e-12, atol=1e-12)
    return model, data, st, ref


@pytest.mark.parametrize(("biases", "normalize"), [(False, True), (True, True), (False, False)])
def test_single_control_step_equals_reference(rng, biases, normalize):
    settings = replace(SETTINGS, brain=BrainConfig(biases=biases, normalize=normalize))
    world = build_world(settings)
    sl = state_slices(3)
    for _ in range(20):
        model, data, st, _ = control_step_against_twin(world, settings, settings.brain, rng, sl, 3)
        np.testing.assert_array_equal(
            data.ctrl, servo_commands_reference(model, data, st[sl["target"]], settings.brain))


def test_servo_guard_holds_every_joint_off_its_limits(rng):
    """Random joint angles near and past the limits: the command towards a limit is at most
    (distance / limit_brake), away from it untouched; with limit_brake = 0 the target as it is."""
    for brake in (0.02, 0.0):
        settings = replace(SETTINGS, brain=BrainConfig(limit_brake=brake))
        world = build_world(settings)
        sl = state_slices(3)
        lim = np.radians(settings.creature.joint_range)
        guarded = 0
        for _ in range(30):
            model, data = random_state(world, rng)
            data.qpos[7:] = rng.uniform(-1.1 * lim, 1.1 * lim, 3)
            data.userdata[:] = rng.normal(size=world.layout.size) * 0.5
            mujoco.mj_forward(model, data)
            target = data.plugin_state[world.brain_state][sl["target"]]
            q = data.qpos[7:]
            if brake:
                bound_up, bound_down = (lim - q) / brake, (-lim - q) / brake
                np.testing.assert_array_equal(data.ctrl, np.clip(target, bound_down, bound_up))
                assert np.all(data.ctrl <= bound_up) and np.all(data.ctrl >= bound_down)
                guarded += int(np.sum(data.ctrl != target))
            else:
                np.testing.assert_array_equal(data.ctrl, target)
        assert not brake or guarded > 0  # the random states did reach the guard


def test_guard_applies_at_every_physics_step():
    """Between control steps the target is held but the command follows the joint angle."""
    world = build_world(SETTINGS)
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = random_genomes(SETTINGS, 1, seed=5)[0]
    lim = np.radians(SETTINGS.creature.joint_range)
    data.qpos[7:] = [0.97 * lim, -0.95 * lim, 0.9 * lim]  # start near the limits
    sl = state_slices(3)
    between = 0  # physics steps that are not control steps and at which the guard acted
    for k in range(1, SETTINGS.physics.substeps * 120 + 1):
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        target = data.plugin_state[world.brain_state][sl["target"]]
        np.testing.assert_array_equal(
            data.ctrl, servo_commands_reference(model, data, target, SETTINGS.brain))
        between += int(k % SETTINGS.physics.substeps != 0 and not np.array_equal(data.ctrl, target))
    assert between > 0


@pytest.mark.parametrize("integrator", ["rk4", "implicitfast"])
def test_short_horizon_equals_a_python_driven_reference(integrator):
    """20 control steps: native brain vs the reference twin setting ctrl on a brain-less copy.
    The twin's servo guard runs in a control callback, which MuJoCo calls at every RK4 stage,
    as the plugin applies the guard at every stage."""
    settings = replace(SETTINGS, physics=replace(SETTINGS.physics, integrator=integrator))
    world = build_world(settings)
    bare = build_spec(settings, brain=False).compile()
    genome = random_genomes(settings, 1, seed=3)[0]
    d_native, d_ref = mujoco.MjData(world.model), mujoco.MjData(bare)
    d_native.userdata[:] = genome
    lim = np.radians(settings.creature.joint_range)
    d_native.qpos[7:] = d_ref.qpos[7:] = [0.97 * lim, -0.95 * lim, 0.9 * lim]  # guard at work
    mujoco.mj_step(world.model, d_native, nstep=20 * settings.physics.substeps)
    phase = np.zeros(3)
    target = np.zeros(3)
    guarded = []

    def guard(m, d):
        d.ctrl[:] = servo_commands_reference(m, d, target, settings.brain)
        guarded.append(not np.array_equal(d.ctrl, target))

    mujoco.set_mjcb_control(guard)
    try:
        for _ in range(20):
            mujoco.mj_forward(bare, d_ref)
            ref = control_step_reference(bare, d_ref, genome, settings.brain, world.layout,
                                         phase, list(world.sensor_sites), world.light,
                                         settings.physics.control_dt)
            target[:] = ref["target"]
            phase = ref["phase_next"]
            mujoco.mj_step(bare, d_ref, nstep=settings.physics.substeps)
    finally:
        mujoco.set_mjcb_control(None)
    assert sum(guarded) > 10  # the guard acted, at many stages
    np.testing.assert_allclose(d_native.qpos, d_ref.qpos, atol=1e-9)
    np.testing.assert_allclose(d_native.qvel, d_ref.qvel, atol=1e-8)


def test_extra_forward_calls_and_rk4_stages_do_not_change_the_episode():
    world = build_world(SETTINGS)
    genome = random_genomes(SETTINGS, 1, seed=4)[0]
    plain, poked = mujoco.MjData(world.model), mujoco.MjData(world.model)
    plain.userdata[:] = poked.userdata[:] = genome
    for _ in range(300):
        mujoco.mj_step(world.model, plain)
        mujoco.mj_forward(world.model, poked)  # a renderer's or an analyst's forward
        mujoco.mj_forward(world.model, poked)
        mujoco.mj_step(world.model, poked)
    assert np.array_equal(plain.qpos, poked.qpos)
    assert np.array_equal(plain.plugin_state, poked.plugin_state)
    rk4 = build_world(replace(SETTINGS, physics=replace(SETTINGS.physics, integrator="rk4")))
    d = mujoco.MjData(rk4.model)
    d.userdata[:] = genome
    mujoco.mj_step(rk4.model, d, nstep=SETTINGS.physics.substeps * 5)
    st = d.plugin_state[rk4.brain_state]
    assert st[state_slices(3)["ticks"]] == 5  # one control step per `substeps` steps, not per stage


def test_other_models_in_the_process_are_undisturbed():
    other = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><freejoint/><geom type="box" size=".1 .2 .3"/></body>'
        "</worldbody></mujoco>")

    def trajectory(interleave):
        d = mujoco.MjData(other)
        d.qvel[:] = [0.1, 0.2, 0.3, 1, 2, 3]
        world = build_world(SETTINGS)
        wd = mujoco.MjData(world.model)
        wd.userdata[:] = 0.3
        for _ in range(200):
            if interleave:
                mujoco.mj_step(world.model, wd, nstep=3)
            mujoco.mj_step(other, d)
        return d.qpos.copy(), d.ctrl.copy()

    a, b = trajectory(False), trajectory(True)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ({"sensors": "nose"}, "names site 'nose', which the model does not have"),
        ({"substeps": "2.5"}, "'substeps' must be an integer"),
        ({"light": "1 2"}, "'light' must be three numbers"),
        ({"r_max": "-1"}, "'r_max' must be a finite number >= 0"),
        ({"slots": "0 0 1", "nslot": "3"}, "'slots' must give each of the 3 actuators a distinct"),
        ({"slots": "0 1 5", "nslot": "4"}, r"'slots' must give .* a distinct slot in \[0, 4\)"),
        ({"slots": "0 1", "nslot": "4"}, "'slots' must give each of the 3 actuators"),
        ({"nslot": "2"}, "'nslot' must be a finite number >= 3"),
        ({"nslot": "17"}, "'nslot' must be an integer in \\[3, 16\\]"),
    ],
)
def test_bad_brain_config_is_refused(config, message):
    spec = build_spec(SETTINGS)
    brain = [p for p in spec.plugins if p.plugin_name == "aquaevo.brain"][0]
    brain.config = {**brain.config, **config}
    with pytest.raises(ValueError, match=message):
        mujoco.MjData(spec.compile())


def test_too_small_userdata_is_refused():
    spec = build_spec(SETTINGS)
    spec.nuserdata = 10
    with pytest.raises(ValueError, match="the genome needs 2033 userdata slots"):
        mujoco.MjData(spec.compile())


def test_genome_layout_is_the_papers():
    layout = SETTINGS.layout
    assert (layout.n_in, layout.n_hidden, layout.n_out) == (29, 58, 6)
    assert layout.size == 29 * 58 + 58 * 6 + 3
    with_b = BrainConfig(biases=True).layout(3, 2)
    assert with_b.size == layout.size + 58 + 6
    parts = layout.unpack(np.arange(layout.size, dtype=float))
    assert parts["W1"].shape == (29, 58) and parts["W1"][0, 1] == 1.0
    assert parts["phi"].tolist() == [layout.size - 3, layout.size - 2, layout.size - 1]
    with pytest.raises(ValueError, match="flat vector of 2033 floats"):
        layout.unpack(np.zeros(5))


def _padded_chains():
    from aquaevo.creature import ChainDesign

    short = ChainDesign(padded_brain=True, pectoral_fin=(0.08, 0.15),
                        bending=("lateral", "vertical", "lateral"))
    long = ChainDesign(padded_brain=True, segments=((0.15, 0.07, 0.04),) * 7,
                       bending=("lateral",) * 7, joint_range=(35.0,) * 7)
    return short, long


@pytest.mark.parametrize("which", [0, 1], ids=["3 joints and fins", "7 joints"])
def test_a_network_sized_for_more_servos_equals_its_twin(rng, which):
    """A chain whose brain has the largest chain's 10 servo slots (its joints in the first,
    its fins in the last two): the plugin's control step is the twin's, slot for slot."""
    chain = _padded_chains()[which]
    settings = replace(SETTINGS, creature=chain, brain=BrainConfig(hidden=8, biases=True))
    world = build_world(settings)
    n = chain.n_actuators
    assert world.layout.n_act == 10 and world.layout.n_out == 20
    sl = state_slices(n, world.layout.n_out)
    for _ in range(10):
        _, _, st, ref = control_step_against_twin(world, settings, settings.brain, rng, sl, n,
                                                  slots=chain.brain_slots)
        np.testing.assert_allclose(st[sl["inputs"]], ref["inputs"], rtol=1e-12, atol=1e-12)
        empty = sorted(set(range(10)) - set(chain.brain_slots[0]))
        assert not st[sl["inputs"]][[6 * s + a for s in empty for a in range(6)]].any()


def test_bodies_of_different_servo_counts_share_a_genome_and_ignore_their_empty_slots(rng):
    """One genome drives both padded chains; genes that only read an empty slot's inputs or
    write its outputs change nothing, to the bit."""
    from aquaevo.evaluate import Evaluator

    for chain in _padded_chains():
        settings = replace(SETTINGS, creature=chain, brain=BrainConfig(hidden=8, biases=True),
                           task=replace(SETTINGS.task, steps=120))
        layout = settings.layout
        assert layout.size == 10 * 7 * 8 + 8 * 8 + 8 + 8 * 20 + 20 + 10
        genome = random_genomes(settings, 1, seed=4)[0]
        other = genome.copy()
        p = layout.unpack(other)  # views into ``other``
        empty = sorted(set(range(10)) - set(chain.brain_slots[0]))
        for s in empty:
            p["W1"][6 * s:6 * s + 6] += 1.0  # the slot's joint inputs (always 0)
            p["W1"][60 + s] += 1.0  # its phase input
            p["W2"][:, 2 * s:2 * s + 2] += 1.0  # its outputs (read by no servo)
            p["b2"][2 * s:2 * s + 2] += 1.0
            p["phi"][s] += 1.0
        f = Evaluator(settings, threads=2).evaluate(np.stack([genome, other]), reuse=False)
        assert f.fitness[0] == f.fitness[1] and np.isfinite(f.fitness[0])


def test_position_servos_hold_the_angle_the_network_sets_and_equal_their_twin(rng):
    """The shark's fins as position servos: the control step's target is the first output times
    the joint's limit (the twin's, to 1e-12), the command closes on it with position_time, the
    second output is unused; the fin settles at its angle; the other servos stay oscillators."""
    from aquaevo.creature import SharkDesign

    brain = BrainConfig(hidden=8, biases=True, position_servos=("m_fin_left", "m_fin_right"),
                        position_time=0.1)
    settings = replace(SETTINGS, creature=SharkDesign(), brain=brain)
    world = build_world(settings)
    pos = settings.position_indices
    assert pos == [3, 4]
    sl = state_slices(5)
    for _ in range(10):
        model, data, st, _ = control_step_against_twin(world, settings, brain, rng, sl, 5,
                                                       position=pos)
        assert np.all(np.abs(st[sl["target"]][pos]) <= np.radians(45) + 1e-12)
        np.testing.assert_allclose(
            data.ctrl, servo_commands_reference(model, data, st[sl["target"]], brain, pos),
            rtol=1e-12, atol=1e-12)
    # held: a genome whose only hidden unit saturates puts both fins at out x 45 deg and keeps
    # them near it, whatever the second output (within 2 deg: a proportional loop on a velocity
    # servo leaves the water's load times position_time / kv)
    model = world.model
    data = mujoco.MjData(model)
    layout = world.layout
    genome = np.zeros(layout.size)
    p = layout.unpack(genome)  # views
    p["b1"][0] = 3.0  # tanh(3) = 0.995
    p["W2"][0, 2 * 3] = 0.3  # left fin: tanh(0.3 x 0.995) = 0.290
    p["W2"][0, 2 * 4] = -0.6  # right fin
    p["W2"][0, 2 * 3 + 1] = 5.0  # its unused second output
    data.userdata[:] = genome
    mujoco.mj_step(model, data, nstep=round(2.0 / model.opt.timestep))
    q = [data.qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]] for i in pos]
    want = np.tanh(np.array([0.3, -0.6]) * np.tanh(3.0)) * np.radians(45)
    np.testing.assert_allclose(q, want, atol=np.radians(2))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"position_servos": ("m9",)}, "brain.position_servos names 'm9', which this flatfish does "
                                   "not have; its servos are m1, m2, m3"),
    ({"position_servos": "m1"}, "brain.position_servos must be a list of distinct servo names"),
    ({"position_time": 0.0}, "brain.position_time must be a finite number of seconds > 0"),
])
def test_bad_position_servos_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EpisodeSettings(brain=BrainConfig(**kwargs))
