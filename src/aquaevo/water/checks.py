"""Closed-form checks of the water, simulated through MuJoCo with the ``aquaevo.water`` plugin.

Each check builds a small model, simulates it, and compares one measured number with the
closed-form answer of eqs. (1) and (2). They are what ``aquaevo validate`` runs, and the test suite
runs the same cases.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

import mujoco
import numpy as np

from aquaevo.water.config import WaterConfig
from aquaevo.water.mjcf import add_water

GRAVITY = 9.80665  # m/s^2
TERMINAL_TOL = 0.005  # terminal velocities within 0.5 %
DRIFT_TOL = 1e-6  # m, neutral body over 5 s
DECAY_TOL = 0.02  # angular-velocity decay within 2 %
MESH_VOLUME_TOL = 1e-6  # relative; mjModel stores mesh vertices as float32


@dataclass(frozen=True)
class Check:
    """One measured-against-expected comparison (keys of ``aquaevo validate --json``)."""

    name: str
    expected: float
    measured: float
    rel_error: float  # |measured - expected| / |expected|; absolute error when expected == 0
    passed: bool
    tolerance: float
    unit: str

    def as_dict(self) -> dict:
        return asdict(self)


def _check(name: str, expected: float, measured: float, tol: float, unit: str) -> Check:
    err = abs(measured - expected) / (abs(expected) if expected else 1.0)
    ok = bool(np.isfinite(measured) and err <= tol)
    return Check(name, float(expected), float(measured), float(err), ok, tol, unit)


def _spec(
    water: WaterConfig, *, timestep: float = 1e-3, integrator: str = "RK4"
) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, -GRAVITY, 0.0]  # the paper's y-up world
    spec.option.timestep = timestep
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    add_water(spec, water)
    return spec


def _k(water: WaterConfig, cd: float) -> float:
    return 0.5 * water.density * cd


def _terminal_speed(model: mujoco.MjModel, seconds: float, dof: int) -> float:
    """Vertical speed (m/s, + up) of a body released at rest, averaged over the last 0.2 s."""
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=round((seconds - 0.2) / model.opt.timestep))
    samples = []
    for _ in range(20):
        mujoco.mj_step(model, data, nstep=round(0.01 / model.opt.timestep))
        samples.append(data.qvel[dof])
    return float(np.mean(samples))


def neutral_drift(water: WaterConfig) -> Check:
    """A body of the water's density (a box and an off-centre sphere, tilted) stays put for 5 s."""
    spec = _spec(water, timestep=1 / 480, integrator="implicitfast")
    body = spec.worldbody.add_body(pos=[0, 5, 0], quat=[0.9, 0.3, 0.2, 0.1])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.3, 0.02, 0.2], density=water.density)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.04, 0, 0], pos=[0.25, 0.05, 0.1],
                  density=water.density)
    model = spec.compile()
    data = mujoco.MjData(model)
    start = data.qpos[:3].copy()
    mujoco.mj_step(model, data, nstep=round(5.0 / model.opt.timestep))
    drift = float(np.linalg.norm(data.qpos[:3] - start))
    return _check("neutral_body_drift_5s", 0.0, drift, DRIFT_TOL, "m")


def sphere_terminal(water: WaterConfig, density: float, name: str) -> Check:
    """A sphere of another density sinks or rises at v = sqrt(|rho_s - rho| V g / (k pi r^2)),
    k = rho C_D / 2."""
    r = 0.05
    spec = _spec(water)
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0], density=density)
    volume = 4 / 3 * math.pi * r**3
    expected = math.copysign(
        math.sqrt(abs(density - water.density) * volume * GRAVITY
                  / (_k(water, water.cd_sphere) * math.pi * r**2)),
        water.density - density,
    )
    measured = _terminal_speed(spec.compile(), 6.0, dof=1)
    return _check(name, expected, measured, TERMINAL_TOL, "m/s")


def box_face_on_terminal(water: WaterConfig) -> Check:
    """A flat box falling face-on (free joint): eq. (2) with S = the face's area, both readings."""
    sx, sy, sz, density = 0.1, 0.02, 0.08, 1200.0
    spec = _spec(water)
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx, sy, sz], density=density)
    weight = (density - water.density) * 8 * sx * sy * sz * GRAVITY
    expected = -math.sqrt(weight / (_k(water, water.cd_box) * 4 * sx * sz))
    measured = _terminal_speed(spec.compile(), 3.0, dof=1)
    return _check(f"box_face_on_terminal_{water.drag}", expected, measured, TERMINAL_TOL, "m/s")


def cube_edge_on_terminal(water: WaterConfig) -> Check:
    """A cube falling edge-on (turned 45 deg about a horizontal axis, on a vertical slide).

    projected: eq. (2) with the exact projected area S = sqrt(2) A of one face;
    pressure : each of the two leading faces feels k (v cos 45)^2 A along its normal, so the
               vertical force is k v^2 A / sqrt(2), half of eq. (2).
    """
    h, density = 0.05, 1500.0
    spec = _spec(water)
    c = math.cos(math.pi / 8)
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[h, h, h], density=density,
                  quat=[c, 0, 0, math.sin(math.pi / 8)])
    area = 4 * h * h
    weight = (density - water.density) * 8 * h**3 * GRAVITY
    effective = area / math.sqrt(2) if water.drag == "pressure" else math.sqrt(2) * area
    expected = -math.sqrt(weight / (_k(water, water.cd_box) * effective))
    measured = _terminal_speed(spec.compile(), 3.0, dof=0)
    return _check(f"cube_edge_on_terminal_{water.drag}", expected, measured, TERMINAL_TOL, "m/s")


def _octahedron(spec: mujoco.MjSpec, name: str, semi: tuple[float, float, float]) -> None:
    a, b, c = semi
    spec.add_mesh(name=name, uservert=[a, 0, 0, -a, 0, 0, 0, b, 0, 0, -b, 0, 0, 0, c, 0, 0, -c])


def _box_mesh(spec: mujoco.MjSpec, name: str, half: tuple[float, float, float]) -> None:
    vert = [s * h for corner in np.ndindex(2, 2, 2)
            for s, h in zip((2 * np.array(corner) - 1), half, strict=True)]
    spec.add_mesh(name=name, uservert=vert)


def mesh_volume(water: WaterConfig) -> Check:
    """The buoyancy of an octahedral mesh (volume 4/3 a b c), read from the plugin's force."""
    semi = (0.3, 0.2, 0.15)
    spec = _spec(water)
    _octahedron(spec, "oct", semi)
    body = spec.worldbody.add_body(pos=[0, 5, 0], quat=[0.8, 0.1, 0.5, 0.2])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="oct", density=water.density)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    volume = data.qfrc_passive[1] / (water.density * GRAVITY)
    expected = 4 / 3 * semi[0] * semi[1] * semi[2]
    return _check("mesh_octahedron_volume", expected, volume, MESH_VOLUME_TOL, "m^3")


def mesh_neutral(water: WaterConfig) -> Check:
    """MuJoCo's mass of a mesh body of the water's density equals rho times the water's volume."""
    spec = _spec(water)
    _octahedron(spec, "oct", (0.3, 0.2, 0.15))
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="oct", density=water.density)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    buoyant_mass = data.qfrc_passive[1] / GRAVITY
    return _check("mesh_buoyancy_equals_mujoco_mass", float(model.body_mass[1]), buoyant_mass,
                  MESH_VOLUME_TOL, "kg")


def mesh_box_terminal(water: WaterConfig) -> Check:
    """A box-shaped triangle mesh falling face-on: eq. (2) with C_D = cd_mesh."""
    half, density = (0.1, 0.02, 0.08), 1200.0
    spec = _spec(water)
    _box_mesh(spec, "brick", half)
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="brick", density=density)
    weight = (density - water.density) * 8 * np.prod(half) * GRAVITY
    expected = -math.sqrt(weight / (_k(water, water.cd_mesh) * 4 * half[0] * half[2]))
    measured = _terminal_speed(spec.compile(), 3.0, dof=1)
    return _check(f"mesh_box_face_on_terminal_{water.drag}", expected, measured, TERMINAL_TOL,
                  "m/s")


def plate_damping_constant(
    water: WaterConfig, half: tuple[float, float, float], axis: int
) -> float:
    """K (N m s^2) in I dw/dt = -K w|w| for a box of half sizes ``half`` spinning about its
    principal ``axis``: the four faces parallel to the axis, exactly integrated."""
    c = half[axis]
    p, q = (half[i] for i in range(3) if i != axis)
    k = _k(water, water.cd_box)
    K = k * c * (p**4 + q**4)
    if water.drag == "projected":
        K += 4 * k * c * p**2 * q**2
    return K


def plate_decay(water: WaterConfig, axis: int, name: str) -> Check:
    """A neutral thin plate spinning about a central principal axis (hinge), no other force:
    w(t) = w0 / (1 + K w0 t / I). About the normal (axis 1) a centroid-sampled face feels
    nothing."""
    half, w0, seconds = (0.15, 0.005, 0.1), 10.0, 1.0
    spec = _spec(water)
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    axis_vec = [0.0, 0.0, 0.0]
    axis_vec[axis] = 1.0
    body.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis_vec)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), density=water.density)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[0] = w0
    mujoco.mj_step(model, data, nstep=round(seconds / model.opt.timestep))
    mass = water.density * 8 * np.prod(half)
    others = [half[i] for i in range(3) if i != axis]
    inertia = mass * (others[0] ** 2 + others[1] ** 2) / 3
    K = plate_damping_constant(water, half, axis)
    expected = w0 / (1 + K * w0 * seconds / inertia)
    return _check(name, expected, float(data.qvel[0]), DECAY_TOL, "rad/s")


SKIN_FRICTION = 0.01  # C_f of the friction checks (any value > 0 is a check)
STATIC_TOL = 1e-9  # a force evaluated at one state against its closed form


def _towed_force(spec: mujoco.MjSpec, speed: float) -> float:
    """The water's force along x (N) on the free body of ``spec`` moving at ``speed`` m/s along
    x, gravity off."""
    spec.option.gravity = [0.0, 0.0, 0.0]
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[0] = speed
    mujoco.mj_forward(model, data)
    return float(data.qfrc_passive[0])


def plate_towed_edgewise(water: WaterConfig) -> Check:
    """A thin plate L x t x w towed edgewise along L at U: its front face's pressure drag and the
    skin friction of the four faces along the flow, 1/2 rho U^2 (C_D t w + 2 C_f (L w + L t)); the
    rear face pulls nothing, and no face feels friction across its normal."""
    water = replace(water, skin_friction=SKIN_FRICTION)
    L, t, w, U = 0.3, 0.004, 0.1, 0.7
    spec = _spec(water)
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[L / 2, t / 2, w / 2], density=1000.0)
    expected = -0.5 * water.density * U**2 * (water.cd_box * t * w + 2 * SKIN_FRICTION *
                                              (L * w + L * t))
    return _check(f"plate_towed_edgewise_skin_friction_{water.drag}", expected,
                  _towed_force(spec, U), STATIC_TOL, "N")


def boxes_towed_face_to_face(water: WaterConfig, occlusion: bool) -> Check:
    """Two boxes touching face to face (the rear one smaller, hinged to the front one), towed along
    their common axis: with occlusion the rear box's front face is covered and only the front
    box's front face pushes; without, both front faces do."""
    water = replace(water, occlusion=occlusion)
    U, front, rear = 0.7, (0.1, 0.04, 0.02), (0.08, 0.03, 0.015)
    spec = _spec(water)
    head = spec.worldbody.add_body()
    head.add_freejoint()
    head.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(front), density=1000.0)
    tail = head.add_body(pos=[-(front[0] + rear[0]), 0, 0])
    tail.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], pos=[rear[0], 0, 0])
    tail.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(rear), density=1000.0)
    faces = 4 * front[1] * front[2] + (0.0 if occlusion else 4 * rear[1] * rear[2])
    expected = -_k(water, water.cd_box) * U**2 * faces
    name = "boxes_towed_face_to_face_" + ("occluded" if occlusion else "open") + f"_{water.drag}"
    return _check(name, expected, _towed_force(spec, U), STATIC_TOL, "N")


def sphere_released_with_added_mass(water: WaterConfig, density: float, name: str) -> Check:
    """A sphere released from rest, drag off, added mass on: it accelerates at
    (rho V - m) g / (m + rho V / 2) (its weight and buoyancy move its mass and half the water it
    displaces); its speed after 0.5 s of RK4 at 1 ms."""
    water = replace(water, added_mass=True, cd_sphere=0.0)
    r, seconds = 0.05, 0.5
    spec = _spec(water)
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0], density=density)
    body.simple = 0  # (added after the water: add_water could not mark it)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=round(seconds / model.opt.timestep))
    volume = 4.0 / 3.0 * np.pi * r**3
    mass, water_mass = density * volume, water.density * volume
    expected = (water_mass - mass) * GRAVITY / (mass + water_mass / 2) * seconds
    return _check(name, expected, float(data.qvel[1]), 1e-9, "m/s")


def munk_moment(water: WaterConfig) -> Check:
    """A plate moving at incidence beta without turning feels the Munk moment -v x (A v), about
    its normal of size U^2 sin(beta) cos(beta) (m_y - m_x), m the added masses along its axes
    (those of its ellipsoid: aquaevo.water.added_mass), turning it broadside."""
    from aquaevo.water.added_mass import geom_added_mass

    water = replace(water, added_mass=True, cd_box=0.0)
    U, beta = 0.5, 0.3
    spec = _spec(water)
    spec.option.gravity = [0.0, 0.0, 0.0]
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.01, 0.04], density=1000.0)
    body.simple = 0
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[:3] = U * np.array([np.cos(beta), np.sin(beta), 0.0])
    mujoco.mj_forward(model, data)
    am, _ = geom_added_mass(model, 0, water.density)
    expected = -U**2 * np.sin(beta) * np.cos(beta) * (am[1] - am[0])
    return _check("plate_munk_moment", float(expected), float(data.qfrc_passive[5]), STATIC_TOL,
                  "N m")


def coasting_energy(water: WaterConfig) -> Check:
    """A hinged pair of plates coasting in still water, gravity and drag off, added mass on:
    the kinetic energy of body and water, 1/2 qvel^T (M + M_a) qvel, is conserved (the
    Kirchhoff forces do no work); its relative change over 1 s of RK4 at 1 ms."""
    water = replace(water, added_mass=True, cd_box=0.0, skin_friction=0.0)
    spec = _spec(water)
    spec.option.gravity = [0.0, 0.0, 0.0]
    head = spec.worldbody.add_body(quat=[0.9, 0.3, 0.2, 0.1])
    head.add_freejoint()
    head.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.005, 0.04], density=1000.0)
    fin = head.add_body(pos=[-0.12, 0, 0])
    fin.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0], pos=[0.02, 0, 0])
    fin.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.004, 0.06], density=1000.0)
    for body in spec.bodies:
        body.simple = 0
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[:] = [0.3, -0.2, 0.1, 1.0, -0.5, 2.0, 3.0]

    def energy() -> float:
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        return 0.5 * float(data.qvel @ full @ data.qvel)

    e0 = energy()
    mujoco.mj_step(model, data, nstep=1000)
    return _check("coasting_energy_with_added_mass", e0, energy(), 1e-6, "J")


def slender_plate(water: WaterConfig, quantity: str, aspect: float = 0.25) -> Check:
    """Shedding: a thin plate (span b, chord c, aspect ratio AR = b / c) towed along its chord at
    U at a small incidence alpha (0.5 deg), every other term off, has the lift of a finite wing by
    Helmbold's rule (1942), C_L = 2 pi AR alpha / (2 + sqrt(AR^2 + 4)), which is Jones's slender
    wing's pi AR alpha / 2 for AR -> 0 and thin-airfoil theory's 2 pi alpha for AR -> infinity,
    and the induced drag D = L alpha / 2 (its trailing edge sheds the water's momentum; the
    leading-edge suction included). The model's own answers differ from these first-order ones
    by O(alpha^2): 5e-4 (lift) and 6e-4 (drag) at 1 deg."""
    water = replace(water, shedding=True, added_mass=False, cd_box=0.0, skin_friction=0.0)
    b, t, U, alpha = 0.05, 0.002, 0.5, math.radians(0.5)
    c = b / aspect
    spec = _spec(water)
    spec.option.gravity = [0.0, 0.0, 0.0]
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[c / 2, t / 2, b / 2], density=1000.0)
    model = spec.compile()
    data = mujoco.MjData(model)
    direction = np.array([math.cos(alpha), math.sin(alpha), 0.0])  # its normal is y
    data.qvel[:3] = U * direction
    mujoco.mj_forward(model, data)
    force = data.qfrc_passive[:3]
    lift = float(force @ np.array([math.sin(alpha), -math.cos(alpha), 0.0]))
    slope = 2 * math.pi * aspect / (2 + math.sqrt(aspect**2 + 4))
    helmbold = 0.5 * water.density * U**2 * b * c * slope * alpha
    if quantity == "lift":
        return _check(f"plate_lift_helmbold_aspect_{aspect:g}", helmbold, lift, 1e-3, "N")
    return _check(f"plate_induced_drag_aspect_{aspect:g}", helmbold * alpha / 2,
                  -float(force @ direction), 1e-3, "N")


def all_checks(water: WaterConfig | None = None) -> list[Callable[[], Check]]:
    """Every closed-form check, as thunks, for the water's own constants (density, drag
    coefficients) and both drag readings. Each check turns on the terms it is about and no
    other (a physical water's friction would change a terminal speed's closed form): the
    water's own occlusion, friction, added mass and shedding are set aside here."""
    water = replace(water or WaterConfig(), occlusion=False, skin_friction=0.0,
                    added_mass=False, shedding=False)
    readings = [replace(water, drag=d) for d in ("pressure", "projected")]
    checks: list[Callable[[], Check]] = [
        lambda: neutral_drift(water),
        lambda: sphere_terminal(water, 1100.0, "sphere_sinking_terminal"),
        lambda: sphere_terminal(water, 900.0, "sphere_rising_terminal"),
        lambda: mesh_volume(water),
        lambda: mesh_neutral(water),
        lambda: sphere_released_with_added_mass(water, 500.0, "sphere_rising_added_mass"),
        lambda: sphere_released_with_added_mass(water, 1500.0, "sphere_sinking_added_mass"),
        lambda: munk_moment(water),
        lambda: coasting_energy(water),
        lambda: slender_plate(water, "lift", 0.25),
        lambda: slender_plate(water, "drag", 0.25),
        lambda: slender_plate(water, "lift", 4.0),
    ]
    for w in readings:
        checks += [
            lambda w=w: box_face_on_terminal(w),
            lambda w=w: cube_edge_on_terminal(w),
            lambda w=w: mesh_box_terminal(w),
            lambda w=w: plate_decay(w, 1, f"plate_spin_about_normal_decay_{w.drag}"),
            lambda w=w: plate_decay(w, 0, f"plate_flap_about_long_axis_decay_{w.drag}"),
            lambda w=w: plate_towed_edgewise(w),
            lambda w=w: boxes_towed_face_to_face(w, True),
            lambda w=w: boxes_towed_face_to_face(w, False),
        ]
    return checks
