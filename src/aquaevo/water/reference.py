"""NumPy reference twin of the ``aquaevo.water`` plugin: the same equations, computed another way.

The plugin integrates each face's drag from the clipped polygon's moments computed with a 7-point
triangle rule; here the moments come from Green's theorem (Gauss-Legendre along each edge), point
velocities from ``mj_objectVelocity``, and every face is built in world coordinates. The tests hold
the two together to ~1e-12 and hold this twin to closed-form physics.
"""

from __future__ import annotations

import mujoco
import numpy as np

from aquaevo.water.config import WaterConfig
from aquaevo.water.geoms import water_geoms

# monomials s^p t^q with p + q <= 3, in the plugin's order
MONOMIALS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3))
_GL_X = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]) + 1.0) / 2.0  # 3-point Gauss on [0, 1]
_GL_W = np.array([5.0, 8.0, 5.0]) / 18.0


def polygon_moments(poly: np.ndarray) -> dict[tuple[int, int], float]:
    """Exact moments int s^p t^q dA (p + q <= 3) of a simple polygon ``poly`` (n, 2), either
    winding."""
    if len(poly) < 3:
        return dict.fromkeys(MONOMIALS, 0.0)
    a, b = poly, np.roll(poly, -1, axis=0)
    x = a[:, None, 0] + _GL_X[None, :] * (b[:, None, 0] - a[:, None, 0])  # (n, 3)
    y = a[:, None, 1] + _GL_X[None, :] * (b[:, None, 1] - a[:, None, 1])
    dy = (b[:, 1] - a[:, 1])[:, None]
    # Green: int x^p y^q dA = oint x^(p+1) y^q / (p+1) dy (counter-clockwise)
    moments = {
        (p, q): float(np.sum(_GL_W * x ** (p + 1) * y**q * dy) / (p + 1)) for p, q in MONOMIALS
    }
    if moments[(0, 0)] < 0:
        moments = {k: -v for k, v in moments.items()}
    return moments


def clip_polygon(poly: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The part of convex polygon ``poly`` (n, 2) where the linear function with vertex values
    ``f`` (n,) is >= 0."""
    out = []
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        if f[i] >= 0:
            out.append(poly[i])
        if f[i] * f[j] < 0:
            out.append(poly[i] + f[i] / (f[i] - f[j]) * (poly[j] - poly[i]))
    return np.array(out).reshape(-1, 2)


def _uncovered(moments: dict, covers, f_of) -> dict:
    """``moments`` less those of the covers (sign, polygon) of the face, each clipped where the
    linear function ``f_of(polygon)`` (its vertex values) is >= 0."""
    for sign, cover in covers:
        part = polygon_moments(clip_polygon(cover, f_of(cover)))
        moments = {key: v - sign * part[key] for key, v in moments.items()}
    return moments


def _poly_mul(a: dict, b: dict) -> dict:
    out: dict = {}
    for (p1, q1), c1 in a.items():
        for (p2, q2), c2 in b.items():
            key = (p1 + p2, q1 + q2)
            out[key] = out.get(key, 0.0) + c1 * c2
    return out


def face_wrench(
    origin: np.ndarray,
    e1: np.ndarray,
    e2: np.ndarray,
    normal: np.ndarray,
    poly: np.ndarray,
    u0: np.ndarray,
    omega: np.ndarray,
    k: float,
    drag: str,
    covers=(),
) -> tuple[np.ndarray, np.ndarray]:
    """Drag force (N) and torque about ``origin`` (N m) on a planar face.

    The face is ``poly`` (n, 2) in coordinates (s, t) along unit axes ``e1``, ``e2`` from
    ``origin``, with outward unit ``normal``; ``u0`` (m/s) is the velocity relative to the water at
    ``origin`` and ``omega`` (rad/s) the body's angular velocity; ``k`` = rho C_D / 2;
    ``covers``: (sign, polygon) parts of the face that feel no water (occlusion).
    """
    b1, b2 = np.cross(omega, e1), np.cross(omega, e2)
    # the local relative velocity u(s, t) = u0 + s b1 + t b2 as a vector-valued polynomial
    u = {(0, 0): u0, (1, 0): b1, (0, 1): b2}
    f = {key: float(vec @ normal) for key, vec in u.items()}  # u . n
    values = np.array([f[(0, 0)] + f[(1, 0)] * s + f[(0, 1)] * t for s, t in poly])
    if not np.any(values > 0):
        return np.zeros(3), np.zeros(3)
    def f_of(p):
        return np.array([f[(0, 0)] + f[(1, 0)] * s + f[(0, 1)] * t for s, t in p])

    moments = _uncovered(polygon_moments(clip_polygon(poly, values)), covers, f_of)
    if drag == "pressure":
        density = {key: -k * c * normal for key, c in _poly_mul(f, f).items()}
    else:
        density = {}
        for (p1, q1), c in f.items():
            for (p2, q2), vec in u.items():
                key = (p1 + p2, q1 + q2)
                density[key] = density.get(key, 0.0) - k * c * vec
    force = sum(vec * moments[key] for key, vec in density.items())
    first_s = sum(vec * moments[(p + 1, q)] for (p, q), vec in density.items())
    first_t = sum(vec * moments[(p, q + 1)] for (p, q), vec in density.items())
    torque = np.cross(e1, first_s) + np.cross(e2, first_t)
    return np.asarray(force, dtype=float), np.asarray(torque, dtype=float)


_R15 = np.sqrt(15.0)
_B1, _B2 = (6 - _R15) / 21, (6 + _R15) / 21
# Dunavant's 7-point rule of degree 5: barycentric points and weights (of the area)
TRIANGLE_RULE = (
    np.array([[1 / 3, 1 / 3, 1 / 3], [1 - 2 * _B1, _B1, _B1], [_B1, 1 - 2 * _B1, _B1],
              [_B1, _B1, 1 - 2 * _B1], [1 - 2 * _B2, _B2, _B2], [_B2, 1 - 2 * _B2, _B2],
              [_B2, _B2, 1 - 2 * _B2]]),
    np.array([9 / 40] + [(155 - _R15) / 1200] * 3 + [(155 + _R15) / 1200] * 3),
)
# a rectangle's rule: cut into 2 x 2 quarters, each with the 2 x 2 Gauss-Legendre rule
_QUARTERS = np.array([-0.5, -0.5, 0.5, 0.5]) + np.array([-1, 1, -1, 1]) * 0.5 / np.sqrt(3.0)


def friction_points(poly: np.ndarray, rectangle: bool) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature points (m, 2) and weights (m,) (m^2) of the skin friction over a face
    polygon: on a centred rectangle 2 x 2 quarters, each with the 2 x 2 Gauss-Legendre rule;
    else a fan of triangles from the first vertex, each with the 7-point rule."""
    if rectangle:
        a, h = poly[2]
        s, t = np.meshgrid(a * _QUARTERS, h * _QUARTERS, indexing="ij")
        return np.stack([s.ravel(), t.ravel()], axis=1), np.full(16, a * h / 4)
    bary, weight = TRIANGLE_RULE
    points, weights = [], []
    for k in range(1, len(poly) - 1):
        tri = poly[[0, k, k + 1]]
        (x1, y1), (x2, y2) = tri[1] - tri[0], tri[2] - tri[0]
        area = 0.5 * abs(x1 * y2 - x2 * y1)
        points.append(bary @ tri)
        weights.append(area * weight)
    if not points:
        return np.zeros((0, 2)), np.zeros(0)
    return np.concatenate(points), np.concatenate(weights)


def face_friction(origin, e1, e2, normal, poly, rectangle, rel_velocity, kf, ref, covers=()):
    """Skin friction -kf |u_t| u_t over a face (force, torque about ``ref``), world frame, less
    its covers; ``rel_velocity(p)``: the velocity relative to the water at the point p."""
    force, torque = np.zeros(3), np.zeros(3)
    for sign, p, rect in ((1.0, poly, rectangle), *((-s, c, False) for s, c in covers)):
        points, weights = friction_points(p, rect)
        for (s, t), w in zip(points, weights, strict=True):
            x = origin + s * e1 + t * e2
            u = rel_velocity(x)
            ut = u - (u @ normal) * normal
            tau = -kf * sign * w * np.linalg.norm(ut) * ut
            force += tau
            torque += np.cross(x - ref, tau)
    return force, torque


def _intersect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The intersection of convex polygons a and b (either winding)."""
    wind = 1.0 if _signed_area(b) >= 0 else -1.0
    out = a
    for i in range(len(b)):
        p, r = b[i], b[(i + 1) % len(b)]
        if len(out) == 0:
            break
        left = wind * ((r[0] - p[0]) * (out[:, 1] - p[1]) - (r[1] - p[1]) * (out[:, 0] - p[0]))
        out = clip_polygon(out, left)
    return out


def _signed_area(p: np.ndarray) -> float:
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


COVER_GAP = 1e-6  # m, as the plugin's


def face_covers(model: mujoco.MjModel, config: WaterConfig,
                qpos: np.ndarray | None = None, gap: float = COVER_GAP) -> dict:
    """The covered parts of every face at the rest pose (occlusion), or at ``qpos``: {(geom,
    face): [(sign, polygon (n, 2)), ...]} in the face coordinates of ``_geom_faces``. Built from
    MuJoCo's own kinematics (the plugin composes the rest pose itself); ``gap`` (m): the plugin's,
    or larger to count a face that a wedge thinner than that separates from a box as covered."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0 if qpos is None else qpos
    mujoco.mj_kinematics(model, data)
    geoms = list(water_geoms(model, config))
    boxes = [g for g, kind in geoms if kind == "box"]
    out = {}
    for g, kind in geoms:
        if kind == "sphere":
            continue
        root = model.body_rootid[model.geom_bodyid[g]]
        for face, (origin, e1, e2, normal, poly, _) in enumerate(_geom_faces(model, data, g, kind)):
            covers = []
            for b in boxes:
                if b == g or model.body_rootid[model.geom_bodyid[b]] != root:
                    continue
                pos, mat, size = data.geom_xpos[b], data.geom_xmat[b].reshape(3, 3), \
                    model.geom_size[b]
                cover = poly
                for i in range(3):
                    for side in (1.0, -1.0):
                        if len(cover) == 0:
                            break
                        x = origin + 2 * gap * normal + cover[:, :1] * e1 + cover[:, 1:] * e2
                        local = (x - pos) @ mat[:, i]
                        cover = clip_polygon(cover, size[i] + gap - side * local)
                if len(cover) >= 3 and polygon_moments(cover)[(0, 0)] > 1e-12:
                    covers.append((1.0, cover))
            pairs = []
            for i in range(len(covers)):
                for j in range(i + 1, len(covers)):
                    both = _intersect(covers[i][1], covers[j][1])
                    if len(both) >= 3 and polygon_moments(both)[(0, 0)] > 1e-12:
                        pairs.append((-1.0, both))
            if covers:
                out[(g, face)] = covers + pairs
    return out


def _geom_faces(model, data, g, kind):
    """A box's or a mesh's faces: (origin, e1, e2, normal, polygon, is a centred rectangle),
    world frame, boxes in the plugin's face order (2 axis + (side > 0))."""
    pos, mat, size = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), model.geom_size[g]
    if kind == "box":
        for origin, e1, e2, normal, poly in _box_faces(pos, mat, size):
            yield origin, e1, e2, normal, poly, True
        return
    for a, b_, c in mesh_world_triangles(model, data, g):
        normal = np.cross(b_ - a, c - a)
        if np.linalg.norm(normal) == 0 or np.linalg.norm(b_ - a) == 0:
            yield a, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((0, 2)), False
            continue
        normal /= np.linalg.norm(normal)
        e1 = (b_ - a) / np.linalg.norm(b_ - a)
        e2 = np.cross(normal, e1)
        poly = np.array([[0.0, 0.0], [(b_ - a) @ e1, 0.0], [(c - a) @ e1, (c - a) @ e2]])
        yield a, e1, e2, normal, poly, False


def _box_faces(pos: np.ndarray, mat: np.ndarray, size: np.ndarray):
    for ax in range(3):
        i1, i2 = (ax + 1) % 3, (ax + 2) % 3
        a, h = size[i1], size[i2]
        poly = np.array([[-a, -h], [a, -h], [a, h], [-a, h]])
        for sign in (-1.0, 1.0):
            normal = sign * mat[:, ax]
            yield pos + size[ax] * normal, mat[:, i1], mat[:, i2], normal, poly


def mesh_world_triangles(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> np.ndarray:
    """The mesh geom's triangles in world coordinates, (nface, 3, 3), oriented outward."""
    mesh = model.geom_dataid[geom]
    va, vn = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    fa, fn = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
    local = model.mesh_vert[va : va + vn].astype(float)
    world = data.geom_xpos[geom] + local @ data.geom_xmat[geom].reshape(3, 3).T
    tris = world[model.mesh_face[fa : fa + fn]]
    if mesh_volume_centroid(tris)[0] < 0:
        tris = tris[:, ::-1]
    return tris


def mesh_volume_centroid(tris: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed volume (m^3) and centre of volume of a closed triangle mesh (nface, 3, 3)."""
    origin = tris.mean(axis=(0, 1))
    p = tris - origin
    v6 = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))
    volume = v6.sum() / 6.0
    centroid = origin + (v6[:, None] * p.sum(axis=1)).sum(axis=0) / (24.0 * volume)
    return float(volume), centroid


def _union_span2(intervals: list[tuple[float, float]]) -> float:
    """The squared lengths of the union of intervals, summed."""
    total, current = 0.0, None
    for lo, hi in sorted(intervals):
        if current is not None and lo <= current[1]:
            current = (current[0], max(current[1], hi))
            continue
        if current is not None:
            total += (current[1] - current[0]) ** 2
        current = (lo, hi)
    if current is not None:
        total += (current[1] - current[0]) ** 2
    return total


def shed_masses(model: mujoco.MjModel, config: WaterConfig, covers: dict) -> dict:
    """Shedding: each box face's shed added mass per length (kg/m) across its two other axes,
    {(geom, face): (m_1, m_2)} (axes (a + 1) % 3 and (a + 2) % 3 of the face's axis a), faces in
    the plugin's order: k pi/4 rho (b^2 - sum c^2), b the face's span across that axis, c the
    spans of the union of the parts of it that ``covers`` (those of :func:`face_covers`) cover,
    k = 2 / (1 + sqrt(1 + (AR/2)^2)) with AR = b / (the box's length along a)."""
    out = {}
    for g, kind in water_geoms(model, config):
        if kind != "box":
            continue
        size = model.geom_size[g]
        for face in range(6):
            ax = face // 2
            masses = []
            for j in range(2):
                other = (ax + 2 - j) % 3
                span = 2.0 * size[other]
                parts = [(float(p[:, 1 - j].min()), float(p[:, 1 - j].max()))
                         for sign, p in covers.get((g, face), ()) if sign > 0]
                open_ = span**2 - _union_span2(parts)
                aspect = span / (2.0 * size[ax])
                k = 2.0 / (1.0 + np.sqrt(1.0 + 0.25 * aspect**2))
                masses.append(np.pi / 4.0 * config.density * k * open_ if open_ > 0 else 0.0)
            if any(masses):
                out[(g, face)] = tuple(masses)
    return out


def shedding_force(masses, face_normal: np.ndarray, across, velocity: np.ndarray
                   ) -> np.ndarray:
    """Lighthill's tail force on an end face with outward normal ``face_normal`` whose centre
    moves at ``velocity`` relative to the water, with shed masses ``masses`` (m_1, m_2) along the
    unit directions ``across`` (n_1, n_2): s sum_j m_j w_j (w_j/2 tau - u n_j), tau =
    -face_normal, u = -V . face_normal, w_j = V . n_j, s = (1 - |w|^2 / u^2)^2 where |w| < u (else
    no force)."""
    u = -float(velocity @ face_normal)
    w = [float(velocity @ n) for n in across]
    cross = w[0] ** 2 + w[1] ** 2
    if u <= 0.0 or cross >= u * u:
        return np.zeros(3)
    s = (1.0 - cross / (u * u)) ** 2
    force = np.zeros(3)
    for m, wj, n in zip(masses, w, across, strict=True):
        force += s * m * wj * (-0.5 * wj * face_normal - u * n)
    return force


def reference_wrenches(
    model: mujoco.MjModel, data: mujoco.MjData, config: WaterConfig | None = None
) -> np.ndarray:
    """Each body's water wrench, (nbody, 6): force (N) and torque (N m) about the body's centre of
    mass ``data.xipos``, world frame. ``data`` must hold positions and velocities (mj_forward)."""
    config = config or WaterConfig()
    out = np.zeros((model.nbody, 6))
    gravity_on = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    rho = config.density
    kf = 0.5 * rho * config.skin_friction
    found = face_covers(model, config) if config.occlusion or config.shedding else {}
    covers = found if config.occlusion else {}
    shed = shed_masses(model, config, found) if config.shedding else {}
    for g, kind in water_geoms(model, config):
        b = model.geom_bodyid[g]
        ref = data.xipos[b]
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        omega, v_com = vel[:3], vel[3:]

        def rel_velocity(p, omega=omega, v_com=v_com, ref=ref):
            return v_com + np.cross(omega, p - ref) - model.opt.wind

        pos, size = data.geom_xpos[g], model.geom_size[g]
        k = 0.5 * rho * config.drag_coefficient(kind)
        force, torque = np.zeros(3), np.zeros(3)

        def add(f, t_about_point, point, force=force, torque=torque, ref=ref):
            force += f
            torque += t_about_point + np.cross(point - ref, f)

        if kind == "sphere":
            volume, centre = 4.0 / 3.0 * np.pi * size[0] ** 3, pos
            u = rel_velocity(pos)
            add(-k * np.pi * size[0] ** 2 * np.linalg.norm(u) * u, np.zeros(3), pos)
        else:
            if kind == "box":
                volume, centre = 8.0 * np.prod(size), pos
            else:
                volume, centre = mesh_volume_centroid(mesh_world_triangles(model, data, g))
            for face, (origin, e1, e2, normal, poly, rect) in enumerate(
                    _geom_faces(model, data, g, kind)):
                if len(poly) == 0:
                    continue
                cov = covers.get((g, face), ())
                if k:
                    f, t = face_wrench(origin, e1, e2, normal, poly, rel_velocity(origin), omega,
                                       k, config.drag, cov)
                    add(f, t, origin)
                if kf:
                    f, t = face_friction(origin, e1, e2, normal, poly, rect, rel_velocity, kf,
                                         ref, cov)
                    force += f
                    torque += t
                if (g, face) in shed:  # (e1, e2: the face's axes (a + 1) % 3, (a + 2) % 3)
                    add(shedding_force(shed[(g, face)], normal, (e1, e2), rel_velocity(origin)),
                        np.zeros(3), origin)
        if gravity_on:
            add(-rho * volume * model.opt.gravity, np.zeros(3), centre)
        out[b, :3] += force
        out[b, 3:] += torque
    return out


def reference_qfrc(
    model: mujoco.MjModel, data: mujoco.MjData, config: WaterConfig | None = None
) -> np.ndarray:
    """The generalized force (nv,) of :func:`reference_wrenches`, as the plugin adds it, and
    with ``added_mass`` the added mass's forces but those in the accelerations (which the plugin
    puts in the mass matrix: ``aquaevo.water.added_mass.reference_added_mass``)."""
    qfrc = np.zeros(model.nv)
    for b, wrench in enumerate(reference_wrenches(model, data, config)):
        if np.any(wrench):
            mujoco.mj_applyFT(model, data, wrench[:3], wrench[3:], data.xipos[b], b, qfrc)
    if config is not None and config.added_mass:  # (its acceleration terms: in the mass matrix)
        from aquaevo.water.added_mass import reference_added_mass

        qfrc += reference_added_mass(model, data, config)[1]
    return qfrc
