"""NumPy twin of the plugin's added mass (``water.added_mass``): Lamb's ellipsoid coefficients
from SciPy's Carlson integral (the plugin runs its own duplication), each body's 6 x 6 added
mass assembled from spatial transforms, and the Kirchhoff forces (equations in
``added_mass.c`` and docs/explanation/water.md, "Added mass")."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from aquaevo.water.config import WaterConfig
from aquaevo.water.geoms import water_geoms

BOX_TO_ELLIPSOID = 2 / math.sqrt(math.pi)  # a box's semi-axes: its half sizes times this


def ellipsoid_added_mass(semi_axes, density: float) -> tuple[np.ndarray, np.ndarray]:
    """Added mass (kg) along and added inertia (kg m^2) about each semi-axis of an ellipsoid in
    ideal fluid (Lamb 1932, art. 373)."""
    from scipy.special import elliprd

    a = np.asarray(semi_axes, dtype=float)
    abc = float(np.prod(a))
    mass = density * 4.0 / 3.0 * math.pi * abc
    k = np.array([2.0 / 3.0 * abc * elliprd(a[(i + 1) % 3] ** 2, a[(i + 2) % 3] ** 2, a[i] ** 2)
                  for i in range(3)])
    am = mass * k / (2 - k)
    ai = np.zeros(3)
    for i in range(3):
        j1, j2 = (i + 1) % 3, (i + 2) % 3
        b2, c2 = a[j1] ** 2, a[j2] ** 2
        if abs(b2 - c2) > 1e-12 * (b2 + c2):
            ai[i] = mass / 5 * (b2 - c2) ** 2 * (k[j2] - k[j1]) / (2 * (b2 - c2) + (b2 + c2) *
                                                                   (k[j1] - k[j2]))
    return am, ai


def geom_added_mass(model: mujoco.MjModel, geom: int, density: float):
    """(added mass, added inertia) along a geom's axes: a sphere is its own ellipsoid; a box and a
    mesh (its geom size, MuJoCo's equivalent-inertia box) the ellipsoid of equal sections."""
    size = model.geom_size[geom]
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_SPHERE:
        return ellipsoid_added_mass([size[0]] * 3, density)
    return ellipsoid_added_mass(BOX_TO_ELLIPSOID * size, density)


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def body_added_mass(model: mujoco.MjModel, data: mujoco.MjData, geoms, coefficients: dict
                    ) -> np.ndarray:
    """A body's added mass (6, 6) about its centre of mass, world frame, (linear, angular)
    order, from its geoms (``coefficients``: geom -> (added mass, added inertia)): each geom's
    block diagonal in its own frame, rotated to the world and moved to the centre of mass by the
    velocity transform nu_geom = S nu_com."""
    body = model.geom_bodyid[geoms[0]]
    out = np.zeros((6, 6))
    for g in geoms:
        am, ai = coefficients[g]
        rot = data.geom_xmat[g].reshape(3, 3)
        local = np.zeros((6, 6))
        local[:3, :3] = rot @ np.diag(am) @ rot.T
        local[3:, 3:] = rot @ np.diag(ai) @ rot.T
        shift = np.eye(6)
        shift[:3, 3:] = -_skew(data.geom_xpos[g] - data.xipos[body])  # v_g = v + w x r
        out += shift.T @ local @ shift
    return out


def reference_added_mass(model: mujoco.MjModel, data: mujoco.MjData,
                         config: WaterConfig) -> tuple[np.ndarray, np.ndarray]:
    """The added mass in joint space (nv, nv), J^T A J summed over bodies, and the rest of the
    Kirchhoff force as a generalized force (nv,), at ``data``'s positions and velocities."""
    coefficients, by_body = {}, {}
    for g, _ in water_geoms(model, config):
        coefficients[g] = geom_added_mass(model, g, config.density)
        by_body.setdefault(int(model.geom_bodyid[g]), []).append(g)
    nv = model.nv
    matrix, qfrc = np.zeros((nv, nv)), np.zeros(nv)
    for body, geoms in by_body.items():
        A = body_added_mass(model, data, geoms, coefficients)
        p = data.xipos[body]
        jacp, jacr = np.zeros((3, nv)), np.zeros((3, nv))
        mujoco.mj_jac(model, data, jacp, jacr, p, body)
        dp, dr = np.zeros((3, nv)), np.zeros((3, nv))
        mujoco.mj_jacDot(model, data, dp, dr, p, body)
        J, Jdot = np.vstack([jacp, jacr]), np.vstack([dp, dr])
        nu = J @ data.qvel
        nu[:3] -= model.opt.wind
        v, w = nu[:3], nu[3:]
        acc0 = Jdot @ data.qvel
        acc0[:3] -= np.cross(w, v)  # the body-frame rate of the linear velocity
        impulse = A @ nu
        force = -A @ acc0
        force[:3] -= np.cross(w, impulse[:3])
        force[3:] -= np.cross(w, impulse[3:]) + np.cross(v, impulse[:3])
        matrix += J.T @ A @ J
        qfrc += J.T @ force
    return matrix, qfrc
