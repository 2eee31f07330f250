"""The flatfish, the world and the light sensors."""

import math

import mujoco
import numpy as np
import pytest

from aquaevo.brain.reference import network_inputs_reference
from aquaevo.creature import FlatfishDesign
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.task.world import build_spec
from aquaevo.tools.gait import SPEED_TOL, joint_speed_excess, random_genomes

SETTINGS = EpisodeSettings()


def test_flatfish_is_the_papers_body_plan():
    model = build_world(SETTINGS).model
    boxes = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
             and model.geom_bodyid[g] > 0]
    spheres = [g for g in range(model.ngeom)
               if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE and model.geom_bodyid[g] > 0]
    assert len(boxes) == 4 and len(spheres) == 2
    sizes = {tuple(model.geom_size[g]) for g in boxes}
    assert len(sizes) == 4  # all of different sizes
    assert model.geom_size[spheres[0], 0] == model.geom_size[spheres[1], 0]
    assert {model.geom_bodyid[g] for g in spheres} == {model.geom_bodyid[boxes[0]]}  # on the head
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == 3 and model.nu == 3
    for j in hinges:
        np.testing.assert_array_equal(model.jnt_axis[j], [0, 0, 1])  # horizontal, across
        np.testing.assert_allclose(model.jnt_range[j], [-math.pi / 3, math.pi / 3])
    assert 0.9 < SETTINGS.creature.length < 1.1


def test_every_part_is_neutrally_buoyant_and_stays_put():
    world = build_world(SETTINGS, brain=False)
    model, data = world.model, mujoco.MjData(world.model)
    volume = sum(8 * np.prod(model.geom_size[g]) if model.geom_type[g] == 6 else
                 4 / 3 * math.pi * model.geom_size[g, 0] ** 3
                 for g in range(model.ngeom) if model.geom_bodyid[g] > 0)
    assert model.body_mass.sum() == pytest.approx(998.203 * volume, rel=1e-12)
    start = data.qpos[:3].copy()
    mujoco.mj_step(model, data, nstep=round(5 / model.opt.timestep))
    assert np.linalg.norm(data.qpos[:3] - start) < 1e-6


def test_servo_gains_give_every_joint_the_same_time_constant():
    world = build_world(SETTINGS)
    model, data = world.model, mujoco.MjData(world.model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inv = np.linalg.inv(full)
    for i in range(model.nu):
        dof = model.jnt_dofadr[model.actuator_trnid[i, 0]]
        kv = model.actuator_gainprm[i, 0]
        assert kv * inv[dof, dof] == pytest.approx(1 / SETTINGS.creature.motor_time_constant)
        assert model.actuator_forcerange[i].tolist() == [-20.0, 20.0]


def test_joint_speed_check_catches_a_chattering_servo():
    """A servo time constant far below dt / 2 chatters against its torque limit."""
    genomes = random_genomes(SETTINGS, 3, seed=0)
    chattering = EpisodeSettings(creature=FlatfishDesign(motor_time_constant=0.0002))
    assert max(joint_speed_excess(chattering, g) for g in genomes) > 0.5
    assert max(joint_speed_excess(SETTINGS, g) for g in genomes) <= SPEED_TOL


def sensor_angles(light, yaw=0.0, pitch=0.0):
    """(alpha, beta) of the left eye with the head turned by yaw (about y) and pitch (about z)."""
    spec = build_spec(EpisodeSettings(task=TaskSettings(light=light)))
    head = spec.body("seg0")
    q_yaw = [math.cos(yaw / 2), 0, math.sin(yaw / 2), 0]
    q_pitch = [math.cos(pitch / 2), 0, 0, math.sin(pitch / 2)]
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, np.array(q_yaw), np.array(q_pitch))
    head.quat = q
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    eye = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "eye_left")
    x = network_inputs_reference(model, data, np.zeros(3), [eye], np.array(light))
    s_a, c_a, s_b, c_b = x[-4:]
    return math.atan2(s_a, c_a), math.atan2(s_b, c_b), data.site_xpos[eye].copy()


def test_light_straight_ahead_at_eye_height_reads_zero():
    _, _, eye = sensor_angles((5.5, 5.0, 0.0))
    alpha, beta, _ = sensor_angles(tuple(eye + [3.0, 0.0, 0.0]))
    assert alpha == pytest.approx(0, abs=1e-12) and beta == pytest.approx(0, abs=1e-12)


def test_sensor_angles_follow_the_head():
    _, _, eye = sensor_angles((5.5, 5.0, 0.0))
    ahead = tuple(eye + [3.0, 0.0, 0.0])
    # the head yawed by +0.4 rad about y: the light, still along world +x, reads -... in its frame
    alpha, beta, _ = sensor_angles(ahead, yaw=0.4)
    assert beta == pytest.approx(0, abs=1e-9)
    assert abs(alpha) == pytest.approx(0.4, abs=0.02)  # the eye moved a little with the head
    # a light 45 deg above the forward axis, in the head's frontal plane: beta = 45 deg
    alpha, beta, _ = sensor_angles(tuple(eye + [2.0, 2.0, 0.0]))
    assert beta == pytest.approx(math.pi / 4, abs=1e-12) and alpha == pytest.approx(0, abs=1e-12)
    # the head pitched up by 0.3 rad: the same light reads 45 - 17 deg
    _, beta, _ = sensor_angles(tuple(eye + [2.0, 2.0, 0.0]), pitch=0.3)
    assert beta == pytest.approx(math.pi / 4 - 0.3, abs=0.02)
