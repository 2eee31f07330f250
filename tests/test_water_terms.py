"""The physical water's terms beside the paper's: occlusion (covered faces feel no water), skin
friction and added mass. Closed forms, invariants, the quadrature's stated error, bad config, and
the paper's water left exactly as it was (the plugin against its twin on random models:
test_plugin.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aquaevo.creature import EelDesign, FishDesign, FlatfishDesign
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water import WaterConfig, add_water, add_water_to_xml, reference_wrenches
from aquaevo.water.added_mass import ellipsoid_added_mass, reference_added_mass
from aquaevo.water.checks import (
    boxes_towed_face_to_face,
    coasting_energy,
    munk_moment,
    plate_towed_edgewise,
    slender_plate,
    sphere_released_with_added_mass,
)
from aquaevo.water.reference import face_covers, polygon_moments, shed_masses

from conftest import BOX

RHO = WaterConfig().density


def plate(size, q=(1, 0, 0, 0), config=None):
    spec = mujoco.MjSpec()
    spec.option.gravity = [0, 0, 0]
    body = spec.worldbody.add_body(quat=list(q))
    body.add_freejoint()
    body.add_geom(type=BOX, size=list(size), density=1000.0)
    add_water(spec, config)
    model = spec.compile()
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("drag", ["pressure", "projected"])
def test_closed_forms_of_validate(drag):
    water = WaterConfig(drag=drag)
    for check in (plate_towed_edgewise(water), boxes_towed_face_to_face(water, True),
                  boxes_towed_face_to_face(water, False), munk_moment(water),
                  sphere_released_with_added_mass(water, 500.0, "up"),
                  sphere_released_with_added_mass(water, 1500.0, "down")):
        assert check.passed and check.rel_error < 1e-12, check
    for quantity, aspect, error in (("lift", 0.25, 2.03e-4), ("drag", 0.25, 2.16e-4),
                                    ("lift", 4.0, 2.03e-4)):  # the O(alpha^2) of 0.5 deg
        check = slender_plate(water, quantity, aspect)
        assert check.passed and check.rel_error == pytest.approx(error, rel=0.01), check
    assert coasting_energy(water).rel_error < 1e-8  # RK4 at 1 ms: truncation error only


def test_skin_friction_of_a_plate_towed_in_its_plane_is_exact_and_linear_in_c_f():
    """Towed in its plane at any heading h, a plate L x t x w feels on each face 1/2 rho C_f U^2
    |h_t| h_t over its area, h_t the heading along the face (a constant integrand: the quadrature
    is exact): -1/2 rho C_f U^2 [2 L w h + 2 t w |h_z| h_z e_z + 2 L t |h_x| h_x e_x]."""
    L, t, w, U = 0.4, 0.002, 0.2, 0.5
    h = np.array([np.cos(0.3), 0.0, np.sin(0.3)])
    for cf in (0.003, 0.012):
        model, data = plate((L / 2, t / 2, w / 2), config=WaterConfig(skin_friction=cf,
                                                                       cd_box=0.0))
        data.qvel[:3] = U * h
        mujoco.mj_forward(model, data)
        expected = -0.5 * RHO * cf * U**2 * (2 * L * w * h
                                             + 2 * t * w * abs(h[2]) * np.array([0, 0, h[2]])
                                             + 2 * L * t * abs(h[0]) * np.array([h[0], 0, 0]))
        np.testing.assert_allclose(data.qfrc_passive[:3], expected, rtol=1e-12)


def _subdivided_friction(size, omega, cf, n):
    """The friction torque on a box spinning at omega, its faces cut into n x n boxes' worth of
    sub-faces (each sub-face's own 3 x 3 rule), from the twin: the converged reference."""
    a = np.array(size)
    total = np.zeros(3)
    model, data = plate(size, config=WaterConfig(skin_friction=cf, cd_box=0.0))
    data.qvel[3:] = omega
    mujoco.mj_forward(model, data)
    # the same face integral by sub-faces: one plugin call per sub-face plate would move its
    # centre, so integrate here directly with a dense Gauss product rule
    x, w = np.polynomial.legendre.leggauss(n)
    for ax in range(3):
        i1, i2 = (ax + 1) % 3, (ax + 2) % 3
        for sign in (-1.0, 1.0):
            s, t = np.meshgrid(a[i1] * x, a[i2] * x, indexing="ij")
            weight = a[i1] * a[i2] * np.outer(w, w)
            p = np.zeros(s.shape + (3,))
            p[..., ax] = sign * a[ax]
            p[..., i1], p[..., i2] = s, t
            u = np.cross(omega, p)
            normal = np.zeros(3)
            normal[ax] = sign
            ut = u - (u @ normal)[..., None] * normal
            tau = -0.5 * RHO * cf * np.linalg.norm(ut, axis=-1)[..., None] * ut
            total += np.einsum("ij,ijk->k", weight, np.cross(p, tau))
    return data.qfrc_passive[3:], total


@pytest.mark.parametrize("omega", [(0.0, 3.0, 0.0), (1.0, 2.0, -0.5), (4.0, 0.0, 0.0)])
def test_friction_quadrature_error_under_rotation_is_as_documented(omega):
    """docs/explanation/water.md: the rectangle's rule (2 x 2 quarters of 2 x 2 Gauss points)
    errs by under 0.3 % on a spinning plate's friction torque (its integrand |u_t| u_t has a
    kink where u_t vanishes, at the spin axis)."""
    size = (0.15, 0.002, 0.05)
    got, converged = _subdivided_friction(size, np.array(omega), 0.01, 200)
    err = np.linalg.norm(got - converged) / np.linalg.norm(converged)
    assert err < 0.003, err


finite = st.floats(-3, 3, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)
size3 = st.tuples(*[st.floats(0.005, 0.4)] * 3)


@settings(max_examples=60, deadline=None)
@given(size=size3, v=vec3, w=vec3)
def test_skin_friction_never_adds_energy(size, v, w):
    """Every quadrature point's power is -kf |u_t|^3 <= 0 (positive weights)."""
    model, data = plate(size, config=WaterConfig(skin_friction=0.01, cd_box=0.0))
    data.qvel[:3], data.qvel[3:] = v, w
    mujoco.mj_forward(model, data)
    assert data.qfrc_passive @ data.qvel <= 1e-15


def test_occlusion_covers_the_faces_a_creature_hides():
    """The eel (its segments narrow towards the tail): every segment's front face is covered
    whole by the one ahead, whose rear face is covered in part; the head's two halves cover each
    other's inner face; the head's front and the tail's rear stay open."""
    water = WaterConfig(occlusion=True)
    model = build_world(EpisodeSettings(creature=EelDesign(), water=water), brain=False).model
    covers = face_covers(model, water)

    def covered(geom: str, face: int) -> float:
        """The covered fraction of a box face (face 2 axis + (side > 0): 1 is the front, x+)."""
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        size = model.geom_size[g]
        area = 4 * size[(face // 2 + 1) % 3] * size[(face // 2 + 2) % 3]
        return sum(s * polygon_moments(p)[(0, 0)] for s, p in covers.get((g, face), [])) / area

    front, rear = 1, 0
    for i in range(1, 6):
        assert covered(f"box{i}", front) == pytest.approx(1.0, abs=1e-4)
        ahead = ["box0_dorsal", "box0_ventral"] if i == 1 else [f"box{i - 1}"]
        for geom in ahead:
            assert 0.2 < covered(geom, rear) < 0.99
    assert covered("box0_dorsal", 2) == pytest.approx(1.0, abs=1e-4)  # y-: on the ventral half
    assert covered("box0_ventral", 3) == pytest.approx(1.0, abs=1e-4)
    assert covered("box0_dorsal", front) == 0 and covered("box5", rear) == 0


@pytest.mark.parametrize("creature", [FlatfishDesign(), EelDesign(), FishDesign()])
def test_occlusion_lowers_every_builtin_creatures_axial_drag(creature):
    """Gliding forward, a creature with occlusion feels less drag than without (fewer faces meet
    the flow), and exactly its unoccluded drag less its covered faces' (twin = plugin)."""
    out = {}
    for occlusion in (False, True):
        water = WaterConfig(occlusion=occlusion)
        world = build_world(EpisodeSettings(creature=creature, water=water), brain=False)
        model, data = world.model, mujoco.MjData(world.model)
        model.opt.gravity[:] = 0
        mujoco.mj_forward(model, data)
        data.qvel[:3] = data.xmat[1].reshape(3, 3) @ np.array([0.5, 0, 0])  # head first
        mujoco.mj_forward(model, data)
        drag = reference_wrenches(model, data, water)[1:, :3].sum(axis=0)
        np.testing.assert_allclose(data.qfrc_passive[:3], drag, rtol=1e-9, atol=1e-12)
        out[occlusion] = np.linalg.norm(drag)
    assert out[True] < out[False]


def test_the_papers_water_keeps_its_models_and_bad_values_are_refused():
    # off by default: the plugin config of the paper's water has no new key
    xml = add_water_to_xml("<mujoco/>")
    assert "skin_friction" not in xml and "occlusion" not in xml
    on = add_water_to_xml("<mujoco/>", WaterConfig(skin_friction=0.01, occlusion=True))
    assert 'key="skin_friction" value="0.01"' in on and 'key="occlusion" value="true"' in on
    with pytest.raises(ValueError, match="water.skin_friction must be a finite number >= 0"):
        WaterConfig(skin_friction=-0.1)
    with pytest.raises(ValueError, match="water.occlusion must be true or false"):
        WaterConfig(occlusion="yes")
    with pytest.raises(ValueError, match="water.shedding must be true or false"):
        WaterConfig(shedding=1)
    assert "shedding" not in xml
    bad = add_water_to_xml("<mujoco><worldbody><body><freejoint/><geom type='box' "
                           "size='.1 .1 .1'/></body></worldbody></mujoco>").replace(
        '<instance name="water">', '<instance name="water"><config key="occlusion" '
        'value="maybe"/>', 1)
    with pytest.raises(ValueError, match="'occlusion' must be 'true' or 'false', got 'maybe'"):
        mujoco.MjModel.from_xml_string(bad)


def test_lamb_coefficients_of_known_shapes():
    """Sphere: 1/2 rho V along every axis, no added inertia; thin disk of radius R: 8/3 rho R^3
    across it and 16/45 rho R^5 about a diameter (Lamb 1932)."""
    am, ai = ellipsoid_added_mass([0.1, 0.1, 0.1], 1000.0)
    np.testing.assert_allclose(am, 0.5 * 1000.0 * 4 / 3 * np.pi * 0.1**3, rtol=1e-14)
    assert np.all(ai == 0)
    am, ai = ellipsoid_added_mass([1.0, 1.0, 1e-7], 1.0)
    assert am[2] == pytest.approx(8 / 3, rel=1e-6) and ai[0] == pytest.approx(16 / 45, rel=1e-6)


def _two_plates(config, quat=(1, 0, 0, 0)):
    spec = mujoco.MjSpec()
    spec.option.gravity = [0, -9.81, 0]
    head = spec.worldbody.add_body(quat=list(quat))
    head.add_freejoint()
    head.add_geom(type=BOX, size=[0.1, 0.005, 0.04], density=900.0)
    fin = head.add_body(pos=[-0.12, 0, 0])
    fin.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], pos=[0.02, 0, 0])
    fin.add_geom(type=BOX, size=[0.02, 0.004, 0.06], density=1100.0)
    add_water(spec, config)
    model = spec.compile()
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("quat", [(1, 0, 0, 0), (0.9, 0.3, 0.2, 0.1)])
def test_the_added_mass_is_in_the_mass_matrix_and_the_motion_follows_it(quat):
    """The plugin's mass matrix is the dry one plus the twin's J^T A J; the accelerations solve
    (M + M_a) qacc = every force but the added mass's acceleration terms; a lone rotated plate (no
    longer 'simple') holds its coupled added mass."""
    water = WaterConfig(added_mass=True)
    model, data = _two_plates(water, quat)
    dry, dry_data = _two_plates(WaterConfig(), quat)
    rng = np.random.default_rng(3)
    data.qvel[:] = dry_data.qvel[:] = rng.normal(size=model.nv)
    mujoco.mj_forward(model, data)
    mujoco.mj_forward(dry, dry_data)
    full, full_dry = np.zeros((model.nv, model.nv)), np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    mujoco.mj_fullM(dry, dry_data, full_dry)
    added, _ = reference_added_mass(model, data, water)
    np.testing.assert_allclose(full, full_dry + added, rtol=0, atol=1e-14 * np.abs(full).max())
    assert np.abs(added[:3, :3] - np.diag(np.diag(added[:3, :3]))).max() > 1e-4 or quat[0] == 1
    force = data.qfrc_passive - data.qfrc_bias + data.qfrc_actuator
    np.testing.assert_allclose(data.qacc, np.linalg.solve(full, force), rtol=1e-9, atol=1e-9)
    # idempotent: again, and a passive stage without a new position stage
    qacc = data.qacc.copy()
    mujoco.mj_forward(model, data)
    assert np.array_equal(qacc, data.qacc)
    mujoco.mj_forwardSkip(model, data, mujoco.mjtStage.mjSTAGE_POS, 0)
    assert np.array_equal(qacc, data.qacc)


@pytest.mark.parametrize("jacobian", ["dense", "sparse"])
def test_the_added_mass_of_a_long_chain_is_the_twins(jacobian):
    """The eel (a free head and five hinges in a chain): the plugin's mass matrix and Kirchhoff
    force are the twin's, at a bent pose, with MuJoCo's dense Jacobians (the plugin's own chain
    products) and its sparse ones (mj_applyFT's sparse path)."""
    def world(water):
        w = build_world(EpisodeSettings(creature=EelDesign(), water=water), brain=False)
        w.model.opt.jacobian = getattr(mujoco.mjtJacobian, f"mjJAC_{jacobian.upper()}")
        return w.model, mujoco.MjData(w.model)

    water = WaterConfig(added_mass=True)
    (model, data), (paper, paper_data) = world(water), world(WaterConfig())
    rng = np.random.default_rng(5)
    hinges = slice(7, model.nq)
    data.qpos[hinges] = paper_data.qpos[hinges] = rng.uniform(-0.5, 0.5, model.nq - 7)
    data.qvel[:] = paper_data.qvel[:] = rng.normal(size=model.nv)
    for m, d in ((model, data), (paper, paper_data)):
        mujoco.mj_forward(m, d)
    full, dry = np.zeros((model.nv, model.nv)), np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    mujoco.mj_fullM(paper, paper_data, dry)
    added, qfrc = reference_added_mass(model, data, water)
    assert np.abs(added[-1, :6]).max() > 1e-3  # the tail's added mass couples to the head
    np.testing.assert_allclose(full, dry + added, rtol=0, atol=1e-13 * np.abs(full).max())
    np.testing.assert_allclose(data.qfrc_passive - paper_data.qfrc_passive, qfrc, rtol=0,
                               atol=1e-10 * np.abs(qfrc).max())


def test_added_mass_refuses_what_cannot_hold_it():
    xml = ("<mujoco><option solver='{solver}'/><worldbody><body{simple}><freejoint/>"
           "<geom type='box' size='.1 .01 .04'/></body></worldbody></mujoco>")
    water = WaterConfig(added_mass=True)
    ok = add_water_to_xml(xml.format(solver="Newton", simple=""), water)
    assert 'simple="false"' in ok
    mujoco.MjModel.from_xml_string(ok)
    bare = ok.replace(' simple="false"', "")  # a model written by hand, without the mark
    with pytest.raises(ValueError, match="is 'simple' to MuJoCo .* <body simple=.false.>"):
        mujoco.MjData(mujoco.MjModel.from_xml_string(bare))
    with pytest.raises(ValueError, match="added_mass needs MuJoCo's Newton or CG solver"):
        mujoco.MjModel.from_xml_string(add_water_to_xml(xml.format(solver="PGS", simple=""),
                                                        water))
    other = ("<mujoco><option solver='Newton' {attrs}>{flags}</option><worldbody><body><freejoint/>"
             "<geom type='box' size='.1 .01 .04'/></body></worldbody></mujoco>")
    for attrs, flags, message in (("noslip_iterations='3'", "", "with the no-slip solver"),
                                  ("", "<flag sleep='enable'/>", "with sleeping trees")):
        bad = add_water_to_xml(other.format(attrs=attrs, flags=flags), water)
        with pytest.raises(ValueError, match=message):
            mujoco.MjData(mujoco.MjModel.from_xml_string(bad))


def test_copied_data_keeps_its_added_mass_once():
    """mj_copyData copies d->M with its added mass: a passive stage on the copy without a new
    position stage must not add it again."""
    model, data = _two_plates(WaterConfig(added_mass=True), (0.9, 0.3, 0.2, 0.1))
    data.qvel[:] = np.arange(model.nv) * 0.1
    mujoco.mj_forward(model, data)
    copy = mujoco.MjData(model)
    mujoco.mj_copyData(copy, model, data)
    mujoco.mj_forwardSkip(model, copy, mujoco.mjtStage.mjSTAGE_POS, 0)
    assert np.array_equal(copy.qacc, data.qacc)


def test_the_servo_rule_sees_the_water_it_drives():
    """With added mass each servo's kv is its wet effective inertia over tau: larger than the dry
    one, and the servos still answer at tau in the water."""
    from dataclasses import replace

    from aquaevo.creature.base import servo_mode_rate

    for creature in (FlatfishDesign(), EelDesign(), FishDesign()):
        wet = EpisodeSettings(creature=creature, water=WaterConfig(added_mass=True))
        dry = replace(wet, water=WaterConfig())
        kv_wet = build_world(wet, brain=False).model.actuator_gainprm[:, 0]
        kv_dry = build_world(dry, brain=False).model.actuator_gainprm[:, 0]
        assert np.all(kv_wet > 1.05 * kv_dry)
        model = build_world(wet, brain=False).model
        rate = servo_mode_rate(model) * creature.motor_time_constant
        assert 1.0 <= rate < 4.0  # the coupled chain's fastest mode, a few times 1 / tau


def test_the_recipe_is_the_physical_water_and_sets_the_water_only():
    """examples/water.toml: `aquaevo evolve --config examples/water.toml --creature NAME` is any
    built-in in the physical water (the bench's physical water is the same)."""
    import tomllib
    from pathlib import Path

    from aquaevo.water.config import PHYSICAL

    doc = tomllib.loads((Path(__file__).parents[1] / "examples" / "water.toml").read_text())
    assert set(doc) == {"water"} and doc["water"] == PHYSICAL


def test_the_physical_water_is_deterministic_across_threads_and_equals_a_serial_loop():
    """The batch on 1 or 2 threads and a plain mj_step loop give the same bits (the added mass's
    mass matrix lives in each simulation's own data)."""
    from dataclasses import replace

    from aquaevo.evaluate import Evaluator, evaluate_serial
    from aquaevo.tools.gait import random_genomes
    from aquaevo.water.config import PHYSICAL

    base = EpisodeSettings(creature=EelDesign(), water=WaterConfig(**PHYSICAL))
    settings = replace(base, task=replace(base.task, steps=120))
    genomes = random_genomes(settings, count=3)
    one = Evaluator(settings, threads=1).evaluate(genomes, reuse=False).fitness
    two = Evaluator(settings, threads=2).evaluate(genomes, reuse=False).fitness
    world = build_world(settings)
    serial = np.array([evaluate_serial(g, world) for g in genomes])
    assert one.tobytes() == two.tobytes() == serial.tobytes()
    assert np.all(np.isfinite(one))


@settings(max_examples=80, deadline=None)
@given(size=size3, v=vec3, w=vec3)
def test_shedding_never_adds_energy(size, v, w):
    """Each trailing edge's power is -s m w^2 u / 2 <= 0: the wake takes energy, never gives it."""
    water = WaterConfig(shedding=True, cd_box=0.0)
    model, data = plate(size, config=water)
    data.qvel[:3], data.qvel[3:] = v, w
    mujoco.mj_forward(model, data)
    assert data.qfrc_passive @ data.qvel <= 1e-15


def _face_to_face(water):
    """The front box and a smaller rear box hinged behind it, touching face to face."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0, 0, 0]
    front, rear = (0.1, 0.04, 0.01), (0.08, 0.03, 0.008)
    head = spec.worldbody.add_body()
    head.add_freejoint()
    head.add_geom(type=BOX, size=list(front), density=1000.0)
    tail = head.add_body(pos=[-(front[0] + rear[0]), 0, 0])
    tail.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], pos=[rear[0], 0, 0])
    tail.add_geom(type=BOX, size=list(rear), density=1000.0)
    add_water(spec, water)
    model = spec.compile()
    return model, mujoco.MjData(model), front, rear


def test_trailing_edges_are_where_the_body_ends():
    """Of two boxes face to face, the rear one's front face is covered whole and sheds nothing;
    the front one's rear face sheds only the span the rear box does not continue, k pi/4 rho
    (b_front^2 - b_rear^2) (Helmbold's k of its own aspect); the rear box's rear face sheds its
    whole span; the same with occlusion off (a trailing edge is where the body ends, whatever the
    drag's faces). Faces 2 axis + (side > 0): x- is the rear (0), x+ the front (1); each face's
    masses across axes (a + 1) % 3 then (a + 2) % 3: for x faces, across y (span z) then across
    z (span y)."""
    rho = WaterConfig().density

    def mass(span, chord):
        k = 2 / (1 + np.sqrt(1 + (span / chord / 2) ** 2))
        return k * np.pi / 4 * rho * span**2

    for occlusion in (False, True):
        water = WaterConfig(shedding=True, occlusion=occlusion, cd_box=0.0)
        model, data, front, rear = _face_to_face(water)
        shed = shed_masses(model, water, face_covers(model, water))
        fy, ry, fl, rl = 2 * front[1], 2 * rear[1], 2 * front[0], 2 * rear[0]
        k = 2 / (1 + np.sqrt(1 + (fy / fl / 2) ** 2))
        # (a cover reaches 1e-6 m past the box that makes it: occlusion's contact gap)
        assert shed[(0, 0)][1] == pytest.approx(k * np.pi / 4 * rho * (fy**2 - ry**2), rel=1e-4)
        assert shed[(0, 1)][1] == pytest.approx(mass(fy, fl), rel=1e-12)
        assert (1, 1) not in shed
        assert shed[(1, 0)][1] == pytest.approx(mass(ry, rl), rel=1e-12)
        # across the thin axis' other direction only the thickness spans the section
        assert shed[(1, 0)][0] == pytest.approx(mass(2 * rear[2], rl), rel=1e-12)
        # moving forward with a sideways drift, the plugin applies them as its twin does
        data.qvel[:3] = [0.4, 0.0, 0.1]
        data.qvel[6] = 1.5
        mujoco.mj_forward(model, data)
        want = np.zeros(model.nv)
        for b, wrench in enumerate(reference_wrenches(model, data, water)):
            mujoco.mj_applyFT(model, data, wrench[:3], wrench[3:], data.xipos[b], b, want)
        np.testing.assert_allclose(data.qfrc_passive, want, rtol=1e-12, atol=1e-15)
        assert np.abs(want).max() > 1e-3


def test_shedding_is_smooth_and_stops_at_45_degrees():
    """A plate towed along its chord at incidence beta: the trailing edge's lift is smooth in
    beta and vanishes, with its slope, as the flow there reaches 45 deg (beyond: attached flow
    fails, it sheds nothing). Past 45 deg the flow leaves through the plate's broad face, whose
    "chord" is the plate's thickness: Helmbold's factor leaves it a small share."""
    water = WaterConfig(shedding=True, cd_box=0.0)
    model, data = plate((0.1, 0.002, 0.025), config=water)

    def lift(beta):
        data.qvel[:] = 0
        data.qvel[:3] = 0.5 * np.array([np.cos(beta), np.sin(beta), 0.0])
        mujoco.mj_forward(model, data)
        return -data.qfrc_passive[1]

    betas = np.radians(np.linspace(1, 60, 60))
    lifts = np.array([lift(b) for b in betas])
    assert np.all(lifts[betas < np.radians(44.9)] > 0)
    assert abs(lift(np.radians(45))) < 1e-20  # (cos = sin to the last bit: 1 - w^2/u^2 ~ 1e-16)
    assert np.all(np.abs(lifts[betas > np.radians(45)]) < 0.15 * lifts.max())
    near = np.radians(45) - np.radians([0.5, 0.25])
    assert lift(near[1]) < 0.3 * lift(near[0])  # the slope reaches 0 too


def test_a_small_wave_makes_elongated_body_theorys_thrust():
    """benchmarks/ebt_thrust.py: the eel towed at U while its hinges hold a small travelling
    wave. The added mass alone makes no mean thrust (periodic fluid impulse); with shedding the
    mean thrust tends to Lighthill's 1/2 m(L) <h_t^2 - U^2 h_x^2> times the tail box's Helmbold
    factor as the tail's flow angle falls (the gate's share shrinking as its square)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    try:
        import ebt_thrust
    finally:
        sys.path.pop(0)
    height, length = EelDesign().tail_height, EelDesign().body_length / EelDesign().segments
    k = 2 / (1 + np.sqrt(1 + (height / length / 2) ** 2))
    gaps = []
    for amplitude in (0.02, 0.01):  # at 1 m/s: the tail's flow within 6 and 3 deg
        kirchhoff = ebt_thrust.mean_thrust(ebt_thrust.ADDED_MASS, amplitude, 1.0)
        shed = ebt_thrust.mean_thrust(ebt_thrust.SHEDDING, amplitude, 1.0)
        assert shed["ebt"] > 0 and shed["tail_flow_angle_deg"] < 7
        assert abs(kirchhoff["thrust"]) < 0.02 * shed["ebt"]
        gaps.append(abs(shed["thrust"] / (k * shed["ebt"]) - 1))
    assert gaps[1] < gaps[0] and gaps[1] < 0.01, gaps
