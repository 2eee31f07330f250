"""The water plugin's own per-body wrenches (``plugin_wrenches``, wrench.c through ctypes): equal to
the NumPy twin on the built-in creatures in the paper's water and in the physical water of
examples/water.toml, what the plugin applies, and read by ``record`` without changing a bit of the
episode."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquaevo.creature import BUILT_IN, KINDS
from aquaevo.evaluate import Evaluator, record
from aquaevo.experiment.settings import load_settings
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.tools.gait import random_genomes
from aquaevo.water import WaterConfig, add_water, plugin_wrenches, reference_wrenches

from conftest import BOX

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "water.toml"
WATERS = {"paper": WaterConfig(), "physical": load_settings(EXAMPLE).episode.water}


def test_the_example_water_has_all_four_terms_on():
    w = WATERS["physical"]
    assert w.occlusion and w.skin_friction > 0 and w.added_mass and w.shedding


def states(model, rng, count=3):
    """The rest pose at rest, then ``count`` random poses (joints within +-0.6 rad of rest) and
    velocities (1 m/s, 1 rad/s scale), each after mj_forward."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    yield data
    for _ in range(count):
        data.qpos[:] = model.qpos0
        data.qpos[7:] += rng.uniform(-0.6, 0.6, model.nq - 7)
        data.qvel[:] = rng.normal(size=model.nv)
        mujoco.mj_forward(model, data)
        yield data


@pytest.mark.parametrize("water", WATERS, ids=str)
@pytest.mark.parametrize("kind", BUILT_IN)
def test_native_wrenches_equal_the_twin_on_every_built_in_creature(kind, water, rng):
    config = WATERS[water]
    model = build_world(EpisodeSettings(creature=KINDS[kind](), water=config), brain=False).model
    for data in states(model, rng):
        native = plugin_wrenches(model, data)
        twin = reference_wrenches(model, data, config)
        scale = np.abs(twin).max()
        assert native.shape == (model.nbody, 6) and scale > 0
        np.testing.assert_allclose(native, twin, rtol=0, atol=1e-12 * scale)
        assert not native[0].any()  # the world body feels no water


@pytest.mark.parametrize("kind", ["flatfish", "eel", "fish", "shark"])
def test_native_wrenches_are_what_the_plugin_applies(kind, rng):
    """In the paper's water (no added mass) on a creature without springs or dampers, the plugin's
    wrenches put through mj_applyFT give qfrc_passive bit for bit; reading them writes nothing in
    the data."""
    model = build_world(EpisodeSettings(creature=KINDS[kind]()), brain=False).model
    assert not model.dof_damping.any() and not model.jnt_stiffness.any()
    for data in states(model, rng):
        before = {f: getattr(data, f).copy() for f in ("qpos", "qvel", "qfrc_passive", "qacc",
                                                         "plugin_state", "cvel", "xipos")}
        wrench = plugin_wrenches(model, data)
        for f, v in before.items():
            assert getattr(data, f).tobytes() == v.tobytes(), f
        applied = np.zeros(model.nv)
        for b, w in enumerate(wrench):
            mujoco.mj_applyFT(model, data, w[:3], w[3:], data.xipos[b], b, applied)
        assert applied.tobytes() == data.qfrc_passive.tobytes()


def test_no_water_or_no_passive_stage_gives_zeros():
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=BOX, size=[0.1, 0.05, 0.02], density=500.0)
    dry = spec.compile()
    data = mujoco.MjData(dry)
    data.qvel[:3] = 1.0
    mujoco.mj_forward(dry, data)
    assert plugin_wrenches(dry, data).shape == (2, 6) and not plugin_wrenches(dry, data).any()
    add_water(spec)
    wet = spec.compile()
    data = mujoco.MjData(wet)
    data.qvel[:3] = 1.0
    mujoco.mj_forward(wet, data)
    assert plugin_wrenches(wet, data)[1, :3].all()  # (translation only: no torque)
    # mj_passive calls no plugin with springs and dampers both off: the water applies nothing
    wet.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SPRING | mujoco.mjtDisableBit.mjDSBL_DAMPER
    mujoco.mj_forward(wet, data)
    assert not data.qfrc_passive.any() and not plugin_wrenches(wet, data).any()


@pytest.mark.parametrize("water", WATERS, ids=str)
def test_record_with_water_forces_changes_no_bit_of_the_episode(water):
    base = EpisodeSettings(creature=KINDS["fish"](), water=WATERS[water])
    settings = replace(base, task=replace(base.task, steps=90))
    world = build_world(settings)
    genome = random_genomes(settings, count=1, seed=3)
    native = Evaluator(settings, threads=1).evaluate(genome, reuse=False).fitness[0]
    bare = record(genome[0], world=world)
    drawn = record(genome[0], world=world, water_forces=True)
    assert np.isfinite(native) and drawn.fitness == bare.fitness == native
    for field in ("time", "body_pos", "body_quat", "joint_angle", "joint_speed", "command",
                  "positive_work", "inputs", "outputs"):
        assert getattr(drawn, field).tobytes() == getattr(bare, field).tobytes(), field
    nbody = len(drawn.body_names)
    assert bare.water_force is None and bare.water_torque is None
    assert drawn.water_force.shape == drawn.water_torque.shape == (91, nbody, 3)
    # every body feels the water at every step, and not buoyancy alone (which is constant)
    assert np.linalg.norm(drawn.water_force, axis=2).min() > 0
    assert np.ptp(drawn.water_force, axis=0).max() > 1e-3
    # the forces drawn are the twin's at the recorded state (here the first)
    data = mujoco.MjData(world.model)
    data.userdata[:] = genome[0]
    mujoco.mj_forward(world.model, data)
    bodies = [mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, n)
              for n in drawn.body_names]
    twin = reference_wrenches(world.model, data, settings.water)[bodies]
    np.testing.assert_allclose(drawn.water_force[0], twin[:, :3], rtol=0,
                               atol=1e-12 * np.abs(twin).max())
    np.testing.assert_allclose(drawn.water_torque[0], twin[:, 3:], rtol=0,
                               atol=1e-12 * np.abs(twin).max())


def test_record_shows_a_progress_bar_on_stderr_only_when_asked(capsys):
    base = EpisodeSettings()
    settings = replace(base, task=replace(base.task, steps=20))
    genome = random_genomes(settings, count=1)[0]
    quiet = record(genome, settings)
    assert capsys.readouterr() == ("", "")
    shown = record(genome, settings, progress=True)
    out, err = capsys.readouterr()
    assert out == "" and "21/21" in err
    assert shown.fitness == quiet.fitness
