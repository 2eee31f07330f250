"""Properties of the NumPy reference twin: physics it must obey whatever the state."""

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aquaevo.water import WaterConfig, add_water, reference_wrenches
from aquaevo.water.reference import clip_polygon, face_wrench, polygon_moments

from conftest import BOX, MESH, SPHERE

finite = st.floats(-3, 3, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)
size3 = st.tuples(*[st.floats(0.005, 0.6)] * 3).map(np.array)
quat = st.tuples(finite, finite, finite, finite).filter(lambda q: np.linalg.norm(q) > 0.1)
drag = st.sampled_from(["pressure", "projected"])
kind = st.sampled_from([BOX, SPHERE, MESH])


def one_body(kind, size, q, wind=(0, 0, 0), gravity=(0, 0, 0), config=None):
    spec = mujoco.MjSpec()
    spec.option.gravity = list(gravity)
    spec.option.wind = list(wind)
    spec.add_mesh(name="hull", uservert=[
        0.3, 0, 0, -0.2, 0.1, 0, 0, 0.25, 0.05, 0, -0.2, -0.1, 0.05, 0.02, 0.3, -0.05, 0, -0.2,
        0.1, 0.1, 0.1])
    body = spec.worldbody.add_body(quat=list(q))
    body.add_freejoint()
    geom = body.add_geom(type=kind, size=list(size) if kind != MESH else [0.1, 0, 0])
    if kind == MESH:
        geom.meshname = "hull"
    add_water(spec, config)
    model = spec.compile()
    return model, mujoco.MjData(model)


def wrench_at(model, data, v, w, config):
    """Water wrench for world linear velocity v of the body origin and world angular velocity w."""
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[1].reshape(3, 3)
    data.qvel[:3] = v
    data.qvel[3:] = rot.T @ w  # free joint angular velocity is local
    mujoco.mj_forward(model, data)
    return reference_wrenches(model, data, config)[1]


@settings(max_examples=80, deadline=None)
@given(kind=kind, size=size3, q=quat, v=vec3, w=vec3, wind=vec3, drag=drag)
def test_drag_never_adds_energy(kind, size, q, v, w, wind, drag):
    config = WaterConfig(drag=drag)
    model, data = one_body(kind, size, q, wind=wind, config=config)
    wrench = wrench_at(model, data, v, w, config)
    u_com = v + np.cross(w, data.xipos[1] - data.xpos[1]) - wind  # relative velocity at the COM
    power = wrench[:3] @ u_com + wrench[3:] @ w
    assert power <= 1e-12 * (1 + np.abs(wrench).max() * (np.abs(u_com).max() + np.abs(w).max()))


@settings(max_examples=40, deadline=None)
@given(kind=kind, size=size3, q=quat, wind=vec3, drag=drag)
def test_drag_vanishes_at_rest_relative_to_the_water(kind, size, q, wind, drag):
    config = WaterConfig(drag=drag)
    model, data = one_body(kind, size, q, wind=wind, config=config)
    assert np.abs(wrench_at(model, data, wind, np.zeros(3), config)).max() < 1e-14


@settings(max_examples=60, deadline=None)
@given(kind=kind, size=size3, q=quat, r=quat, v=vec3, w=vec3, drag=drag)
def test_wrench_rotates_with_body_and_velocity(kind, size, q, r, v, w, drag):
    config = WaterConfig(drag=drag)
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(r) / np.linalg.norm(r))
    rot = rot.reshape(3, 3)
    q2 = np.zeros(4)
    mujoco.mju_mulQuat(q2, np.asarray(r) / np.linalg.norm(r), np.asarray(q) / np.linalg.norm(q))
    m1, d1 = one_body(kind, size, q, config=config)
    m2, d2 = one_body(kind, size, q2, config=config)
    a = wrench_at(m1, d1, v, w, config)
    b = wrench_at(m2, d2, rot @ v, rot @ w, config)
    scale = 1e-12 * (1 + np.abs(a).max())
    np.testing.assert_allclose(b[:3], rot @ a[:3], atol=scale)
    np.testing.assert_allclose(b[3:], rot @ a[3:], atol=scale)


@settings(max_examples=60, deadline=None)
@given(size=size3, q=quat, v=vec3)
def test_projected_reading_of_translating_box_is_eq2_with_exact_projected_area(size, q, v):
    config = WaterConfig(drag="projected")
    model, data = one_body(BOX, size, q, config=config)
    wrench = wrench_at(model, data, v, np.zeros(3), config)
    axes = data.xmat[1].reshape(3, 3)
    speed = np.linalg.norm(v)
    if speed == 0:
        return
    sx, sy, sz = size
    area = np.array([4 * sy * sz, 4 * sx * sz, 4 * sx * sy])  # faces normal to x, y, z
    projected = float(np.sum(area * np.abs(axes.T @ (v / speed))))
    eq2 = -0.5 * config.density * config.cd_box * projected * speed * v
    np.testing.assert_allclose(wrench[:3], eq2, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(wrench[3:], 0, atol=1e-12 * (1 + np.abs(eq2).max()))


@settings(max_examples=60, deadline=None)
@given(size=size3, q=quat, v=vec3)
def test_pressure_reading_is_at_most_eq2_and_equal_face_on(size, q, v):
    config = WaterConfig(drag="pressure")
    model, data = one_body(BOX, size, q, config=config)
    pressure = wrench_at(model, data, v, np.zeros(3), config)[:3]
    projected = wrench_at(model, data, v, np.zeros(3), WaterConfig(drag="projected"))[:3]
    assert np.linalg.norm(pressure) <= np.linalg.norm(projected) * (1 + 1e-12) + 1e-15
    # face-on: the velocity along one of the box's axes
    axis = data.xmat[1].reshape(3, 3)[:, 1]
    face_on = wrench_at(model, data, axis * 2.0, np.zeros(3), config)[:3]
    expected = -0.5 * config.density * config.cd_box * 4 * size[0] * size[2] * 4.0 * axis
    np.testing.assert_allclose(face_on, expected, rtol=1e-12, atol=1e-12)


def brute_force_face(poly_half, u0, omega, e1, e2, n, k, drag, cells):
    """Midpoint-rule integral of the drag over a rectangle split into cells x cells."""
    a, h = poly_half
    s = (np.arange(cells) + 0.5) / cells * 2 * a - a
    t = (np.arange(cells) + 0.5) / cells * 2 * h - h
    S, T = np.meshgrid(s, t, indexing="ij")
    r = S[..., None] * e1 + T[..., None] * e2
    u = u0 + np.cross(omega, r)
    un = u @ n
    push = np.where(un > 0, un, 0.0)
    dF = -k * (push**2)[..., None] * n if drag == "pressure" else -k * push[..., None] * u
    dA = (2 * a / cells) * (2 * h / cells)
    return dF.sum(axis=(0, 1)) * dA, np.cross(r, dF).sum(axis=(0, 1)) * dA


@pytest.mark.parametrize("drag", ["pressure", "projected"])
def test_exact_face_integral_matches_a_converging_subdivision(drag, rng):
    """The 'exact' integral is the limit of ever finer subdivision: within 0.5 % at 1000 x 1000
    cells, and closer than at 100 x 100 (a face only a corner of which pushes needs many)."""
    e1, e2, n = np.eye(3)
    for _ in range(10):
        u0, omega = rng.normal(size=3), rng.normal(size=3) * 5
        half = rng.uniform(0.05, 0.5, 2)
        poly = np.array([[-half[0], -half[1]], [half[0], -half[1]], [half[0], half[1]],
                         [-half[0], half[1]]])
        exact = face_wrench(np.zeros(3), e1, e2, n, poly, u0, omega, 700.0, drag)
        scale = np.abs(np.concatenate(exact)).max() + 1e-12
        errs = []
        for cells in (100, 1000):
            approx = brute_force_face(half, u0, omega, e1, e2, n, 700.0, drag, cells)
            errs.append(np.abs(np.concatenate(approx) - np.concatenate(exact)).max() / scale)
        assert errs[1] < 5e-3 and (errs[1] < errs[0] or errs[0] < 1e-9)


def test_spinning_plate_feels_water_a_centroid_sample_would_miss():
    """A plate spinning about its own normal: every face's centroid velocity is tangential."""
    model, data = one_body(BOX, (0.2, 0.01, 0.1), (1, 0, 0, 0))
    wrench = wrench_at(model, data, np.zeros(3), np.array([0, 4.0, 0]), WaterConfig())
    assert wrench[4] < -1e-4 and np.abs(wrench[:3]).max() < 1e-12


def test_polygon_moments_of_known_shapes():
    square = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)  # [0,2] x [0,1]
    m = polygon_moments(square)
    assert m[(0, 0)] == pytest.approx(2) and m[(1, 0)] == pytest.approx(2)
    assert m[(2, 0)] == pytest.approx(8 / 3) and m[(3, 0)] == pytest.approx(4)
    assert m[(1, 2)] == pytest.approx(2 * 1 / 3) and m[(0, 3)] == pytest.approx(0.5)
    tri = np.array([[0, 0], [1, 0], [0, 1]], float)[::-1]  # clockwise is fine too
    mt = polygon_moments(tri)
    assert mt[(0, 0)] == pytest.approx(0.5) and mt[(1, 1)] == pytest.approx(1 / 24)
    assert mt[(2, 1)] == pytest.approx(1 / 60)  # 2! 1! / 5!
    half = clip_polygon(square, square[:, 0] - 1.0)  # keep x >= 1
    assert polygon_moments(half)[(0, 0)] == pytest.approx(1)
