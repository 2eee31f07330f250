"""Creatures as a part a user swaps: the built-in body plans (flatfish, eel, fish), their settings,
and what every part of the pipeline reads from them."""

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.brain.reference import network_inputs_reference
from aquaevo.creature import (
    ChainDesign,
    EelDesign,
    FishDesign,
    FlatfishDesign,
    RayDesign,
    SharkDesign,
    creature_from_dict,
    creature_named,
)
from aquaevo.creature.base import (
    rest_geometry,
    servo_mode_rate,
    servo_stability,
    spring_mode_rate,
)
from aquaevo.creature.mjcf import geom_volume
from aquaevo.evaluate import Evaluator, evaluate_serial, record
from aquaevo.experiment.run import evolve
from aquaevo.experiment.rundir import saved_settings
from aquaevo.experiment.settings import Settings, _coerce, load_settings, replace_settings
from aquaevo.measure.convergence import refined
from aquaevo.measure.signals import travelling_wave
from aquaevo.physics import PhysicsSettings
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.task.world import build_spec
from aquaevo.tools.gait import random_genomes
from aquaevo.water import WaterConfig, reference_wrenches
from aquaevo.water.config import PHYSICAL

# the chain twice: its defaults (three sideways joints and a caudal fin), and one that mixes both
# bendings, with pectoral fins that pitch and without a caudal fin
MIXED = ChainDesign(bending=("lateral", "vertical", "lateral"), pectoral_fin=(0.08, 0.15),
                    caudal_fin=(0.0, 0.0))
# the ray twice too: its default passive bends (two servos), and its bends driven (four)
ACTIVE_RAY = RayDesign(bend="active")
BUILT_IN = [FlatfishDesign(), EelDesign(), FishDesign(), SharkDesign(), RayDesign(), ChainDesign(),
            MIXED, ACTIVE_RAY]
IDS = [c.kind for c in BUILT_IN[:-2]] + ["chain-mixed", "ray-active"]
NEW = [EelDesign(), FishDesign(), SharkDesign(), RayDesign(), ChainDesign(), MIXED, ACTIVE_RAY]
NEW_IDS = ["eel", "fish", "shark", "ray", "chain", "chain-mixed", "ray-active"]


def _head_roll(data, body=1):
    """Angle (deg) between the head's y axis and the world's up."""
    return math.degrees(math.acos(np.clip(data.xmat[body].reshape(3, 3)[1, 1], -1, 1)))


@pytest.mark.parametrize("creature", BUILT_IN, ids=IDS)
def test_every_built_in_is_neutral_and_stays_put(creature):
    world = build_world(EpisodeSettings(creature=creature), brain=False)
    model, data = world.model, mujoco.MjData(world.model)
    volume = sum(geom_volume(model, g) for g in range(model.ngeom) if model.geom_bodyid[g] > 0)
    assert model.body_mass.sum() == pytest.approx(998.203 * volume, rel=1e-12)
    start = data.qpos.copy()
    mujoco.mj_step(model, data, nstep=round(3 / model.opt.timestep))
    # a body whose centre of mass is below its centre of buoyancy settles; it does not drift
    assert np.linalg.norm(data.qpos[:3] - start[:3]) < 1e-3
    assert np.abs(data.qvel).max() < 1e-3


@pytest.mark.parametrize("creature", BUILT_IN, ids=IDS)
def test_every_built_in_declares_what_the_pipeline_reads(creature):
    world = build_world(EpisodeSettings(creature=creature))
    model = world.model
    assert model.nu == creature.n_actuators == len(creature.actuator_names)
    assert [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i)
            for i in range(model.nu)] == creature.actuator_names
    head = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, creature.root)
    assert model.body_parentid[head] == 0 and model.jnt_type[model.body_jntadr[head]] == 0
    assert len(world.sensor_sites) == 2
    assert all(model.site_bodyid[s] == head for s in world.sensor_sites)  # eyes on the head
    for name in creature.body_names:
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0
    rest = rest_geometry(model, head)
    assert rest["length"] == pytest.approx(creature.length, rel=1e-9)
    tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    axis = data.xmat[head].reshape(3, 3)[:, 0]
    if creature.kind == "ray":  # its tip: the left fin's outer trailing corner
        fin = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "fin_left_rear")
        assert model.site_bodyid[tip] == fin
        assert data.site_xpos[tip][2] == pytest.approx(-(creature.body[2] / 2 + creature.fin[2]))
        assert data.site_xpos[tip] @ axis == pytest.approx(-creature.fin[0] / 2)
    else:  # the rear-most point
        assert data.site_xpos[tip] @ axis == pytest.approx(rest["front"] - rest["length"],
                                                           abs=1e-9)
    assert set(creature.wave_actuators) <= set(creature.actuator_names)
    # the genome matches the declared servos and eyes
    n = creature.n_actuators
    assert world.layout.n_in == 7 * n + 4 * 2 and world.layout.n_out == 2 * n


def test_eel_and_fish_undulate_sideways_the_flatfish_up_and_down():
    for creature, axis in ((FlatfishDesign(), [0, 0, 1]), (EelDesign(), [0, 1, 0]),
                           (FishDesign(), [0, 1, 0])):
        model = build_world(EpisodeSettings(creature=creature)).model
        hinges = [j for j in range(model.njnt) if model.jnt_type[j] == 3]
        assert len(hinges) == creature.n_actuators
        for j in hinges:
            np.testing.assert_array_equal(model.jnt_axis[j], axis)
    shark = build_world(EpisodeSettings(creature=SharkDesign())).model
    axes = [shark.jnt_axis[shark.actuator_trnid[i, 0]].tolist() for i in range(shark.nu)]
    assert axes == [[0, 1, 0]] * 3 + [[0, 0, 1]] * 2  # the fish's three, then its fins' pitch
    eel = EelDesign()
    assert eel.segments >= 6
    fish = FishDesign()
    # a stiff fore-body (the longest part, the head itself), 3 joints behind it, and a caudal
    # fin plate, the tallest and the thinnest part
    heights = [s[1] for s in fish.segments]
    widths = [s[2] for s in fish.segments]
    assert fish.segments[0][0] >= 0.4 * fish.length and len(fish.segments) == 4
    assert heights[-1] == max(heights) and widths[-1] == min(widths)


@pytest.mark.parametrize("creature", NEW, ids=NEW_IDS)
def test_eel_and_fish_right_themselves_in_roll(creature):
    world = build_world(EpisodeSettings(creature=creature), brain=False)
    model, data = world.model, mujoco.MjData(world.model)
    half = math.radians(30) / 2
    data.qpos[3:7] = [math.cos(half), math.sin(half), 0, 0]  # rolled 30 deg about the head's x
    mujoco.mj_forward(model, data)
    assert _head_roll(data) == pytest.approx(30, abs=1e-6)
    mujoco.mj_step(model, data, nstep=round(6 / model.opt.timestep))
    assert _head_roll(data) < 10  # its ballast brings it back up (the water damps the swing)
    # without ballast a neutral body has no righting moment: it stays rolled
    world = build_world(EpisodeSettings(creature=replace(creature, ballast=0.0)), brain=False)
    model, data = world.model, mujoco.MjData(world.model)
    data.qpos[3:7] = [math.cos(half), math.sin(half), 0, 0]
    mujoco.mj_step(model, data, nstep=round(6 / model.opt.timestep))
    assert _head_roll(data) == pytest.approx(30, abs=0.5)


@pytest.mark.parametrize("creature", NEW, ids=NEW_IDS)
def test_the_brains_inputs_see_the_light_from_the_new_heads(creature):
    """The brain's inputs (its NumPy twin, held to the plugin by test_brain) see the light
    from the new heads."""
    settings = EpisodeSettings(creature=creature, task=TaskSettings(light=(2.0, 6.0, -1.5)))
    world = build_world(settings)
    model, data = world.model, mujoco.MjData(world.model)
    genome = random_genomes(settings, 1, seed=3)[0]
    data.userdata[:] = genome
    mujoco.mj_step(model, data, nstep=30)
    mujoco.mj_forward(model, data)
    phi = world.layout.unpack(genome)["phi"]
    x = network_inputs_reference(model, data, phi, list(world.sensor_sites),
                                 np.array(settings.task.light), settings.brain)
    # the light is ahead, above and to the left (-z is the head's left): both eyes agree
    n = creature.n_actuators
    sin_alpha, sin_beta = x[7 * n::4], x[7 * n + 2::4]
    assert len(sin_alpha) == 2
    assert np.all(np.abs(x) <= 1 + 1e-9)
    assert np.all(sin_beta > 0)
    # at t = 0 the creature is straight: the left eye sees the light more to the left
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    x0 = network_inputs_reference(model, data, phi, list(world.sensor_sites),
                                  np.array(settings.task.light), settings.brain)
    alpha = np.arctan2(x0[7 * n::4], x0[7 * n + 1::4])
    assert np.all(alpha < 0)


@pytest.mark.parametrize("creature", NEW, ids=NEW_IDS)
def test_batch_equals_serial_for_the_new_creatures(creature):
    settings = EpisodeSettings(creature=creature, task=TaskSettings(steps=90))
    genomes = random_genomes(settings, 3, seed=1)
    world = build_world(settings)
    batch = Evaluator(world=world, threads=2).evaluate(genomes, reuse=False).fitness
    serial = [evaluate_serial(g, world) for g in genomes]
    assert batch.tolist() == serial
    assert record(genomes[0], world=world).fitness == serial[0]


def test_the_creatures_own_substeps_win_and_refine():
    settings = EpisodeSettings(creature=EelDesign(substeps=4))
    assert settings.physics.substeps == 4
    assert build_world(settings).model.opt.timestep == pytest.approx(1 / 240)
    fine = refined(settings, 2)
    assert fine.physics.substeps == 8 and fine.creature.substeps is None
    assert build_world(fine).model.opt.timestep == pytest.approx(1 / 480)
    # the largest a creature may declare refines too (the check multiplies by 4)
    big = refined(EpisodeSettings(creature=EelDesign(substeps=64)), 4)
    assert big.physics.substeps == 256
    assert Settings(creature=EelDesign(substeps=3)).episode.physics.substeps == 3
    assert EpisodeSettings(creature=EelDesign()).physics.substeps == 3  # the eel's default
    assert EpisodeSettings(creature=FishDesign()).physics.substeps == 3  # the fish's too
    assert EpisodeSettings(creature=FishDesign(substeps=None)).physics.substeps == 2  # the run's
    with pytest.raises(ValueError, match="creature.substeps must be an integer"):
        EelDesign(substeps=0)


def test_a_water_that_sheds_gives_a_creature_without_its_own_substeps_a_finer_step():
    """The substeps rule reads the water: in a water that sheds, a creature without its own
    substeps (the flatfish, an MJCF creature) runs at least 3 (1/180 s), and dt/2 and dt/4 still
    double and quadruple them; one with its own keeps them; the paper's water keeps the run's."""
    from aquaevo.water.config import PHYSICAL

    shedding = WaterConfig(**PHYSICAL)
    assert EpisodeSettings().physics.substeps == 2
    assert EpisodeSettings(water=shedding).physics.substeps == 3
    assert EpisodeSettings(water=WaterConfig(**{**PHYSICAL, "shedding": False})).physics.substeps \
        == 2
    fine = EpisodeSettings(water=shedding, physics=PhysicsSettings(substeps=4))
    assert fine.physics.substeps == 4  # (at least: a finer run's own stays)
    base = EpisodeSettings(water=shedding)
    assert [refined(base, k).physics.substeps for k in (2, 4)] == [6, 12]
    assert EpisodeSettings(creature=RayDesign(substeps=2), water=shedding).physics.substeps == 2


def test_servo_stability_is_measured_and_warned():
    """The servos' fastest coupled mode sets the explicit timestep: 8 ms servos on an eel at
    1/120 s are beyond RK4's stability (the eel therefore declares 1/180 s); the defaults are
    not."""
    for creature in BUILT_IN:
        assert servo_stability(build_world(EpisodeSettings(creature=creature)).model) is None
    stiff = EelDesign(segments=8, substeps=None)
    model = build_world(EpisodeSettings(creature=stiff)).model
    assert servo_mode_rate(model) * model.opt.timestep > 2.785
    assert "raise creature.motor_time_constant" in servo_stability(model)
    fine = build_world(EpisodeSettings(creature=stiff, physics=PhysicsSettings(substeps=4))).model
    assert servo_stability(fine) is None
    implicit = build_world(EpisodeSettings(creature=stiff, physics=PhysicsSettings(
        integrator="implicitfast"))).model
    assert servo_stability(implicit) is None
    # a joint spring rings undamped: the passive ray's, too stiff for its step, is warned of
    # (its mode, sqrt(k / I) with every other freedom free, grows as bend_frequency)
    rates = [spring_mode_rate(build_world(EpisodeSettings(
        creature=RayDesign(bend_frequency=f))).model) for f in (3.0, 100.0)]
    assert rates[1] == pytest.approx(rates[0] * 100 / 3, rel=1e-9)
    assert rates[0] > 2 * math.pi * 3.0  # (free, the rear part rings faster than held)
    sprung = build_world(EpisodeSettings(creature=RayDesign(bend_frequency=100.0))).model
    assert "lower creature.bend_frequency" in servo_stability(sprung)
    assert spring_mode_rate(build_world(EpisodeSettings(creature=ACTIVE_RAY)).model) == 0


def test_creature_kinds_from_toml(tmp_path):
    assert isinstance(creature_from_dict({}, _coerce), FlatfishDesign)  # no kind: flatfish
    eel = creature_from_dict({"kind": "eel", "segments": 7}, _coerce)
    assert isinstance(eel, EelDesign) and eel.segments == 7
    with pytest.raises(ValueError, match=r"creature.eye_spacing is a key of kind flatfish, not "
                                         r"of kind eel; valid keys for eel are: kind, ballast"):
        creature_from_dict({"kind": "eel", "eye_spacing": 0.1}, _coerce)
    with pytest.raises(ValueError, match="creature.kind must be one of 'flatfish', 'eel', "
                                         "'fish', 'shark', 'ray', 'chain', 'mjcf', got 'squid'"):
        creature_from_dict({"kind": "squid"}, _coerce)
    with pytest.raises(ValueError, match="creature.fin_range is a key of kind shark, not of "
                                         "kind fish"):
        creature_from_dict({"kind": "fish", "fin_range": 20.0}, _coerce)
    with pytest.raises(ValueError, match="creature.fin_forward must put the fin's root on the "
                                         "fore-body's flank"):
        creature_from_dict({"kind": "shark", "fin_forward": 0.5}, _coerce)
    with pytest.raises(ValueError, match="creature.fin_forward / fin_up put the fin through the "
                                         "eye"):
        creature_from_dict({"kind": "shark", "fin_forward": 0.1, "fin_up": 0.02}, _coerce)
    with pytest.raises(ValueError, match="at most 15 boxes for a shark"):
        creature_from_dict({"kind": "shark", "joint_range": [30.0] * 15,
                            "segments": [[0.4, 0.14, 0.07]] + [[0.05, 0.05, 0.02]] * 15}, _coerce)
    with pytest.raises(ValueError, match="creature.fin's thickness"):
        creature_from_dict({"kind": "ray", "fin": [0.3, 0.08, 0.3]}, _coerce)
    with pytest.raises(ValueError, match="creature.eye_radius must be at most"):
        creature_from_dict({"kind": "ray", "eye_radius": 0.1}, _coerce)
    with pytest.raises(ValueError, match='creature.bend must be "active" .* or "passive" .*'
                                         "got 'sprung'"):
        creature_from_dict({"kind": "ray", "bend": "sprung"}, _coerce)
    with pytest.raises(ValueError, match="creature.bend_frequency must be a finite number > 0"):
        creature_from_dict({"kind": "ray", "bend_frequency": 0}, _coerce)
    with pytest.raises(ValueError, match="unknown config key creature.fins; valid keys for "
                                         "kind fish"):
        creature_from_dict({"kind": "fish", "fins": 2}, _coerce)
    with pytest.raises(ValueError, match="creature.segments must be an integer in"):
        creature_from_dict({"kind": "eel", "segments": 4}, _coerce)
    with pytest.raises(ValueError, match="creature.joint_range must list 3 limits"):
        creature_from_dict({"kind": "fish", "joint_range": [30, 30]}, _coerce)
    path = tmp_path / "fish.toml"
    path.write_text('[creature]\nkind = "fish"\nballast = 0.4\n')
    settings = load_settings(path)
    assert settings.creature == FishDesign(ballast=0.4)
    assert creature_named("eel") == EelDesign()
    with pytest.raises(ValueError, match="--creature must be one of flatfish, eel, fish, shark, "
                                         "ray, chain .* or a path ending in .xml"):
        creature_named("squid")


@pytest.mark.parametrize("kind", ["eel", "fish", "shark", "ray", "chain"])
def test_a_short_evolution_of_each_new_creature_runs_and_resumes(kind, tmp_path):
    base = replace_settings(Settings(creature=creature_named(kind)),
                            ga={"population": 8, "elite": 2, "parents": 2, "random": 2},
                            task={"steps": 60}, run={"generations": 3})
    whole = evolve(base, tmp_path / "whole", threads=2, progress=False)
    assert whole["convergence"]["passed"]
    assert saved_settings(tmp_path / "whole") == base
    assert f'kind = "{kind}"' in (tmp_path / "whole" / "config.toml").read_text()
    part = replace_settings(base, run={"generations": 2})
    evolve(part, tmp_path / "part", threads=1, progress=False)
    cfg = tmp_path / "part" / "config.toml"
    cfg.write_text(cfg.read_text().replace("generations = 2", "generations = 3"))
    evolve(None, tmp_path / "part", resume=True, threads=2, progress=False)
    def rows(run):  # elapsed_s aside
        return [",".join(line.split(",")[:5] + line.split(",")[6:]) for line in
                (tmp_path / run / "history.csv").read_text().splitlines()]

    assert rows("part") == rows("whole")


def test_an_old_config_without_kind_reads_as_the_flatfish(tmp_path):
    path = tmp_path / "config.toml"
    path.write_text("[creature]\njoint_range = 50.0\n[physics]\nsubsteps = 2\n")
    settings = load_settings(path)
    assert settings.creature == FlatfishDesign(joint_range=50.0)


@pytest.mark.parametrize("water", [WaterConfig(), WaterConfig(**PHYSICAL)],
                         ids=["paper", "physical"])
def test_the_sharks_fins_lift_it_up_or_down(water):
    """Gliding forward, both fins pitched leading edge up lift the shark (the water's vertical
    force on them points up) and pitch its nose up about its centre of mass; pitched down, the
    reverse; one fin up and one down roll it."""
    world = build_world(EpisodeSettings(creature=SharkDesign(), water=water), brain=False)
    model = world.model
    fins = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"fin_{s}")
            for s in ("left", "right")]
    joints = [model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in (3, 4)]

    def wrench(left, right):
        data = mujoco.MjData(model)
        data.qpos[joints[0]], data.qpos[joints[1]] = math.radians(left), math.radians(right)
        data.qvel[:3] = [0.4, 0.0, 0.0]  # forward (the head's x is the world's x at rest)
        mujoco.mj_forward(model, data)
        w = reference_wrenches(model, data, water)
        com = data.subtree_com[1]
        force = w[fins, :3].sum(axis=0)
        torque = sum(w[b, 3:] + np.cross(data.xipos[b] - com, w[b, :3]) for b in fins)
        return force, torque

    level, level_torque = wrench(0, 0)  # (the fins' buoyancy, and the fins' drag)
    up, nose_up = (a - b for a, b in zip(wrench(15, 15), (level, level_torque), strict=True))
    down, nose_down = (a - b for a, b in zip(wrench(-15, -15), (level, level_torque),
                                             strict=True))
    assert up[1] > 0.05 and down[1] < -0.05 and up[1] == pytest.approx(-down[1], rel=0.2)
    assert nose_up[2] > 0 and nose_down[2] < 0  # +z torque: nose (+x) towards +y
    _, roll = wrench(15, -15)  # left (-z) fin lifts, right fin pushes down
    roll = roll - level_torque
    assert abs(roll[0]) > 5 * abs(roll[2])


@pytest.mark.parametrize("water", [WaterConfig(), WaterConfig(**PHYSICAL)],
                         ids=["paper", "physical"])
def test_the_rays_fins_push_with_a_wave_along_their_chord(water):
    """The ray with its bends driven (``bend = "active"``, four servos): both fins flapping
    +-30 deg at 1 Hz (a positive flap lifts either tip), their rear parts bending +-30 deg a
    quarter beat behind (a positive bend raises the trailing edge), a wave
    from the leading to the trailing edge: the ray swims forward, more than 1 m in 8 s, and the
    analysis's wave measure calls it head_to_tail (flap leading bend by a quarter beat); with
    the wave reversed, backwards; it keeps its heading and roll (the fins mirror each other)."""
    world = build_world(EpisodeSettings(creature=ACTIVE_RAY, water=water), brain=False)
    model = world.model
    travel = {}
    for lag in (90, -90):  # the trailing edge's, behind the leading edge's (deg)
        data, angles = mujoco.MjData(model), []
        w, amp = 2 * math.pi, math.radians(30)
        for _ in range(round(8.0 / model.opt.timestep)):
            flap = amp * w * math.cos(w * data.time)
            bend = amp * w * math.cos(w * data.time - math.radians(lag))
            data.ctrl[:] = [flap, bend, flap, bend]
            mujoco.mj_step(model, data)
            angles.append(data.qpos[[model.jnt_qposadr[model.actuator_trnid[i, 0]]
                                     for i in (0, 1)]].copy())
        travel[lag] = data.qpos[0]
        wave = travelling_wave(np.array(angles)[len(angles) // 2::2], 2 * model.opt.timestep)
        assert wave["direction"] == ("head_to_tail" if lag > 0 else "tail_to_head")
        assert wave["phase_lag_rad"][0] == pytest.approx(math.radians(lag), abs=0.4)
        # no sideways drift and no roll or yaw: the head's lateral axis stays the world's z (to
        # the last bits' asymmetry, which the physical water's climb amplifies to a millimetre)
        assert abs(data.qpos[2]) < 0.01
        np.testing.assert_allclose(data.xmat[1].reshape(3, 3)[:, 2], [0, 0, 1], atol=0.01)
    assert travel[90] > 1.0 and travel[-90] < 0


def test_the_passive_rays_rear_fin_rings_at_its_natural_frequency():
    """With ``bend = "passive"`` each fin's rear part hangs on a torsional spring k = I (2 pi f)^2
    (I its inertia about the hinge, from the box's closed form): held still at the front (the
    disc welded to the world, the flap locked by a huge armature), out of the water and without
    gravity, a rear part let go at 5 deg rings at bend_frequency, to the step's accuracy; the
    spring is the model's, and only the bends have one."""
    assert RayDesign().bend == "passive" and RayDesign().n_actuators == 2  # the default ray's
    for frequency in (2.0, 3.0, 5.0):
        ray = RayDesign(bend="passive", bend_frequency=frequency)
        spec = build_spec(EpisodeSettings(creature=ray), brain=False, water=False)
        spec.delete(spec.joint("root"))
        spec.option.gravity = [0, 0, 0]
        model = spec.compile()
        rear = model.body("fin_left_rear").id
        inertia = model.body_inertia[rear][2] + model.body_mass[rear] * (
            (1 - ray.fin_split) * ray.fin[0] / 2) ** 2  # (about z, at the hinge)
        bend = model.joint("j_bend_left").id
        assert model.jnt_stiffness[bend] == pytest.approx(inertia * (2 * math.pi * frequency) ** 2,
                                                          rel=1e-9)
        assert [model.jnt_stiffness[model.joint(f"j_flap_{s}").id] for s in ("left", "right")] \
            == [0, 0]
        model.dof_armature[model.jnt_dofadr[model.joint("j_flap_left").id]] = 1e9
        data = mujoco.MjData(model)
        data.qpos[model.jnt_qposadr[bend]] = math.radians(5)
        angle = []
        for _ in range(round(2.0 / model.opt.timestep)):
            mujoco.mj_step(model, data)
            angle.append(data.qpos[model.jnt_qposadr[bend]])
        angle = np.array(angle)
        ups = np.flatnonzero((angle[:-1] < 0) & (angle[1:] >= 0))  # upward zero crossings
        period = (ups[-1] - ups[0]) / (len(ups) - 1) * model.opt.timestep
        assert 1 / period == pytest.approx(frequency, rel=0.01)
        assert np.abs(angle).max() == pytest.approx(math.radians(5), rel=0.01)  # undamped


@pytest.mark.parametrize("water", [WaterConfig(), WaterConfig(**PHYSICAL)],
                         ids=["paper", "physical"])
def test_the_passive_rays_flap_alone_makes_the_wave_and_the_thrust(water):
    """A flexible fin: both flaps +-30 deg at 2 Hz and no bend command (the passive ray has two
    servos, the flaps): the sprung rear parts lag the flap (the analysis's wave of the left
    fin's two hinges is head_to_tail) and the ray swims forward more than 1 m in 8 s, level and
    straight; the same fins made rigid (a 30 Hz spring) push next to nothing (< 0.2 m)."""
    travel = {}
    for frequency in (3.0, 30.0):
        ray = RayDesign(bend="passive", bend_frequency=frequency)
        world = build_world(EpisodeSettings(creature=ray, water=water), brain=False)
        model = world.model
        assert model.nu == 2 and ray.actuator_names == ["m_flap_left", "m_flap_right"]
        joints = [model.jnt_qposadr[model.joint(n).id] for n in ray.wave_joints]
        data, angles = mujoco.MjData(model), []
        w, amp = 4 * math.pi, math.radians(30)
        for _ in range(round(8.0 / model.opt.timestep)):
            data.ctrl[:] = amp * w * math.cos(w * data.time)
            mujoco.mj_step(model, data)
            angles.append(data.qpos[joints].copy())
        travel[frequency] = data.qpos[0]
        assert abs(data.qpos[2]) < 0.01
        np.testing.assert_allclose(data.xmat[1].reshape(3, 3)[:, 2], [0, 0, 1], atol=0.01)
        if frequency == 3.0:
            wave = travelling_wave(np.array(angles)[len(angles) // 2::2], 2 * model.opt.timestep)
            assert wave["direction"] == "head_to_tail"
    assert travel[3.0] > 1.0 and abs(travel[30.0]) < 0.2
