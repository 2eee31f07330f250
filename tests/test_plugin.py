"""The C plugin against its NumPy twin, and its behaviour inside MuJoCo."""

import copy
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aquaevo.water import WaterConfig, add_water, add_water_to_xml, reference_qfrc

from conftest import BOX, random_water_spec

configs = st.builds(
    WaterConfig,
    density=st.floats(500, 1500),
    cd_sphere=st.floats(0, 3),
    cd_box=st.floats(0, 3),
    cd_mesh=st.floats(0, 3),
    drag=st.sampled_from(["pressure", "projected"]),
    skin_friction=st.sampled_from([0.0, 0.004, 0.02]),
    occlusion=st.booleans(),
    added_mass=st.booleans(),
    shedding=st.booleans(),
)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), config=configs)
def test_plugin_equals_reference_on_random_states(seed, config):
    rng = np.random.default_rng(seed)
    spec = random_water_spec(rng)
    add_water(spec, config)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[:] = rng.normal(size=model.nv) * rng.choice([0.1, 1.0, 5.0])
    mujoco.mj_forward(model, data)
    expected = reference_qfrc(model, data, config)
    scale = np.max(np.abs(expected))
    assert scale > 0
    np.testing.assert_allclose(data.qfrc_passive, expected, rtol=0, atol=1e-12 * scale)


def test_plugin_equals_reference_along_a_trajectory(rng):
    """Under RK4 (four plugin calls a step) the forces stay equal state by state."""
    spec = random_water_spec(rng, nbody=2)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    add_water(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[:] = rng.normal(size=model.nv)
    for _ in range(50):
        mujoco.mj_step(model, data, nstep=7)
        mujoco.mj_forward(model, data)
        expected = reference_qfrc(model, data)
        np.testing.assert_allclose(data.qfrc_passive, expected, atol=1e-12 * np.abs(expected).max())


def test_model_without_water_is_untouched_by_the_loaded_library():
    """The same trajectory, bit for bit, in a process that never loaded the plugin."""
    script = textwrap.dedent(
        """
        import sys, mujoco, numpy as np
        if sys.argv[1] == "with":
            import aquaevo  # loads and registers the plugin library
        xml = '''<mujoco><option density="1.2" viscosity="1e-5" wind="0.3 0 0"/><worldbody>
          <geom type="plane" size="3 3 .1"/>
          <body pos="0 0 1"><freejoint/><geom type="box" size=".1 .2 .05"/>
            <body pos=".2 0 0"><joint type="hinge" axis="0 1 0" damping=".1"/>
              <geom type="sphere" size=".07"/></body></body></worldbody></mujoco>'''
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        d.qvel[:] = np.linspace(-1, 1, m.nv)
        mujoco.mj_step(m, d, nstep=3000)
        print(np.concatenate([d.qpos, d.qvel]).tobytes().hex())
        """
    )
    out = {
        mode: subprocess.run([sys.executable, "-c", script, mode], capture_output=True, text=True,
                             check=True).stdout
        for mode in ("without", "with")
    }
    assert out["with"] == out["without"] and len(out["with"]) > 100


def test_only_the_model_with_water_feels_it():
    plain = mujoco.MjSpec()
    body = plain.worldbody.add_body(pos=[0, 0, 1])
    body.add_freejoint()
    body.add_geom(type=BOX, size=[0.1, 0.1, 0.1])
    wet = plain.copy()
    add_water(wet)
    m_wet, m_dry = wet.compile(), plain.compile()
    d_wet, d_dry = mujoco.MjData(m_wet), mujoco.MjData(m_dry)
    for m, d in ((m_wet, d_wet), (m_dry, d_dry)):
        d.qvel[:] = 1.0
        mujoco.mj_forward(m, d)
    assert np.all(d_dry.qfrc_passive == 0)
    assert np.all(d_wet.qfrc_passive != 0)


def test_excluded_groups_and_world_geoms_feel_nothing():
    xml = """<mujoco><worldbody><geom type="box" size="1 1 1" pos="0 0 -3"/>
      <body><freejoint/><geom type="box" size=".1 .1 .1" group="3"/>
      <geom type="capsule" size=".1 .1" group="4"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(
        add_water_to_xml(xml, WaterConfig(exclude_groups=(3, 4)))
    )
    data = mujoco.MjData(model)
    data.qvel[:] = 2.0
    mujoco.mj_forward(model, data)
    assert np.all(data.qfrc_passive == 0)


def test_buoyancy_follows_gravity_and_its_switch():
    spec = mujoco.MjSpec()
    spec.option.gravity = [3.0, 0.0, -4.0]
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=BOX, size=[0.1, 0.2, 0.3])
    add_water(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    volume = 8 * 0.1 * 0.2 * 0.3
    np.testing.assert_allclose(data.qfrc_passive[:3], -998.203 * volume * np.array([3.0, 0, -4.0]),
                               rtol=1e-14)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY
    mujoco.mj_forward(model, data)
    assert np.all(data.qfrc_passive == 0)


def test_moving_with_the_current_feels_no_drag():
    spec = mujoco.MjSpec()
    spec.option.gravity = [0, 0, 0]
    spec.option.wind = [0.4, -0.2, 0.1]
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=BOX, size=[0.1, 0.2, 0.3])
    add_water(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[:3] = model.opt.wind
    mujoco.mj_forward(model, data)
    assert np.abs(data.qfrc_passive).max() < 1e-15
    data.qvel[:3] = 0.0  # at rest in a current: pushed downstream
    mujoco.mj_forward(model, data)
    assert data.qfrc_passive[:3] @ model.opt.wind > 0


@pytest.mark.parametrize("how", ["copy", "deepcopy"])
def test_copied_data_continues_identically(rng, how):
    spec = random_water_spec(rng, nbody=2)
    add_water(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[:] = rng.normal(size=model.nv)
    mujoco.mj_step(model, data, nstep=100)
    twin = copy.copy(data) if how == "copy" else copy.deepcopy(data)
    mujoco.mj_step(model, data, nstep=200)
    mujoco.mj_step(model, twin, nstep=200)
    assert np.array_equal(data.qpos, twin.qpos) and np.array_equal(data.qvel, twin.qvel)


def test_batch_of_data_is_bit_identical_to_serial(rng):
    """Each MjData owns its plugin data: a threaded batch equals a serial loop."""
    spec = random_water_spec(rng, nbody=2)
    add_water(spec)
    model = spec.compile()
    n, steps = 6, 300
    qvel0 = rng.normal(size=(n, model.nv))
    serial = []
    for i in range(n):
        d = mujoco.MjData(model)
        d.qvel[:] = qvel0[i]
        mujoco.mj_step(model, d, nstep=steps)
        serial.append(np.concatenate([d.qpos, d.qvel]))
    from mujoco import rollout

    state0 = np.zeros((n, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    for i in range(n):
        d = mujoco.MjData(model)
        d.qvel[:] = qvel0[i]
        mujoco.mj_getState(model, d, state0[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    datas = [mujoco.MjData(model) for _ in range(2)]
    states, _ = rollout.rollout(model, datas, state0, nstep=steps)
    final = states[:, -1, 1:]  # FULLPHYSICS = time, qpos, qvel, ...
    for i in range(n):
        assert np.array_equal(final[i, : model.nq + model.nv], serial[i])
