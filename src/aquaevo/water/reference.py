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

# monomials s^p t^q with p + q <= 3, in the plugin's order
MONOMIALS = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3))
_GL_X = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]) + 1.0) / 2.0  # 3-point Gauss on [0, 1]
_GL_W = np.array([5.0, 8.0, 5.0]) / 18.0
_SUPPORTED = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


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
) -> tuple[np.ndarray, np.ndarray]:
    """Drag force (N) and torque about ``origin`` (N m) on a planar face.

    The face is ``poly`` (n, 2) in coordinates (s, t) along unit axes ``e1``, ``e2`` from
    ``origin``, with outward unit ``normal``; ``u0`` (m/s) is the velocity relative to the water at
    ``origin`` and ``omega`` (rad/s) the body's angular velocity; ``k`` = rho C_D / 2.
    """
    b1, b2 = np.cross(omega, e1), np.cross(omega, e2)
    # the local relative velocity u(s, t) = u0 + s b1 + t b2 as a vector-valued polynomial
    u = {(0, 0): u0, (1, 0): b1, (0, 1): b2}
    f = {key: float(vec @ normal) for key, vec in u.items()}  # u . n
    values = np.array([f[(0, 0)] + f[(1, 0)] * s + f[(0, 1)] * t for s, t in poly])
    if not np.any(values > 0):
        return np.zeros(3), np.zeros(3)
    moments = polygon_moments(clip_polygon(poly, values))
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


def _water_geoms(model: mujoco.MjModel, config: WaterConfig):
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 or int(model.geom_group[g]) in config.exclude_groups:
            continue
        kind = _SUPPORTED.get(int(model.geom_type[g]))
        if kind is None:
            raise ValueError(f"geom {g} has a type the water does not model")
        yield g, kind


def reference_wrenches(
    model: mujoco.MjModel, data: mujoco.MjData, config: WaterConfig | None = None
) -> np.ndarray:
    """Each body's water wrench, (nbody, 6): force (N) and torque (N m) about the body's centre of
    mass ``data.xipos``, world frame. ``data`` must hold positions and velocities (mj_forward)."""
    config = config or WaterConfig()
    out = np.zeros((model.nbody, 6))
    gravity_on = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    rho = config.density
    for g, kind in _water_geoms(model, config):
        b = model.geom_bodyid[g]
        ref = data.xipos[b]
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        omega, v_com = vel[:3], vel[3:]

        def rel_velocity(p, omega=omega, v_com=v_com, ref=ref):
            return v_com + np.cross(omega, p - ref) - model.opt.wind

        pos, mat, size = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), model.geom_size[g]
        k = 0.5 * rho * config.drag_coefficient(kind)
        force, torque = np.zeros(3), np.zeros(3)

        def add(f, t_about_point, point, force=force, torque=torque, ref=ref):
            force += f
            torque += t_about_point + np.cross(point - ref, f)

        if kind == "sphere":
            volume, centre = 4.0 / 3.0 * np.pi * size[0] ** 3, pos
            u = rel_velocity(pos)
            add(-k * np.pi * size[0] ** 2 * np.linalg.norm(u) * u, np.zeros(3), pos)
        elif kind == "box":
            volume, centre = 8.0 * np.prod(size), pos
            for origin, e1, e2, normal, poly in _box_faces(pos, mat, size):
                f, t = face_wrench(origin, e1, e2, normal, poly, rel_velocity(origin), omega, k,
                                   config.drag)
                add(f, t, origin)
        else:
            tris = mesh_world_triangles(model, data, g)
            volume, centre = mesh_volume_centroid(tris)
            for a, b_, c in tris:
                normal = np.cross(b_ - a, c - a)
                if np.linalg.norm(normal) == 0 or np.linalg.norm(b_ - a) == 0:
                    continue
                normal /= np.linalg.norm(normal)
                e1 = (b_ - a) / np.linalg.norm(b_ - a)
                e2 = np.cross(normal, e1)
                poly = np.array([[0.0, 0.0], [(b_ - a) @ e1, 0.0], [(c - a) @ e1, (c - a) @ e2]])
                f, t = face_wrench(a, e1, e2, normal, poly, rel_velocity(a), omega, k, config.drag)
                add(f, t, a)
        if gravity_on:
            add(-rho * volume * model.opt.gravity, np.zeros(3), centre)
        out[b, :3] += force
        out[b, 3:] += torque
    return out


def reference_qfrc(
    model: mujoco.MjModel, data: mujoco.MjData, config: WaterConfig | None = None
) -> np.ndarray:
    """The generalized force (nv,) of :func:`reference_wrenches`, as the plugin adds it."""
    qfrc = np.zeros(model.nv)
    for b, wrench in enumerate(reference_wrenches(model, data, config)):
        if np.any(wrench):
            mujoco.mj_applyFT(model, data, wrench[:3], wrench[3:], data.xipos[b], b, qfrc)
    return qfrc
