"""What every creature declares, and the parts the built-in body plans share.

A creature is a frozen dataclass (its settings, the ``[creature]`` table of a run's TOML, with a
``kind`` key) that can add itself to an ``MjSpec`` and declares, for the world, the brain, the
evaluation, the replay, the report and the analysis:

- ``body_names``: its bodies, the root (the head, free) first;
- ``actuator_names``: its velocity servos, in the brain's order (each on a hinge);
- ``sensor_names``: its light sensors (sites), in the brain's order;
- ``tip_site``: the site marking the tail tip (for the analysis), or None (then the rear-most
  point of its geoms at rest);
- ``wave_actuators``: the servos whose joint angles make the body's wave (default: all);
  ``wave_joints``: the hinges that do, where some have no servo (default None: those servos');
- ``substeps``: physics steps per control step it needs (None: the run's ``physics.substeps``).

The body length is measured on the compiled model (``rest_length``), the same way for every kind.
"""

from __future__ import annotations

import math
from typing import ClassVar

import mujoco
import numpy as np

WATER_DENSITY = 998.2030  # kg/m^3: the water's default density (WaterConfig.density)
MAX_SERVOS, MAX_EYES = 16, 8  # what the brain plugin supports


def positive(owner: str, name: str, value, *, allow_zero: bool = False) -> float:
    """``value`` as a float, or ValueError naming ``creature.<name>``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) \
            or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{owner}.{name} must be a finite number {bound}, got {value!r}")
    return float(value)


def check_substeps(value, limit: int = 64) -> None:
    if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                              or not 1 <= value <= limit):
        raise ValueError(f"creature.substeps must be an integer in [1, {limit}] or unset (the "
                         f"run's physics.substeps), got {value!r}")


# physics steps per 1/60 s control step at least, for a creature without its own ``substeps``, in
# a water that sheds: the flatfish's wide plates shed at their trailing edges, and at 1/120 s its
# gaits miss the timestep criterion (studies/physical-water/)
SHEDDING_SUBSTEPS = 3


def substeps_in(creature, run_substeps: int, shedding: bool) -> int:
    """The physics steps per control step a creature runs at: its own ``substeps`` if it has
    them, else the run's, raised to SHEDDING_SUBSTEPS in a water that sheds."""
    own = getattr(creature, "substeps", None)
    if own is not None:
        return own
    return max(run_substeps, SHEDDING_SUBSTEPS) if shedding else run_substeps


def check_boxes(segments, lo: int, kind: str) -> tuple[tuple[float, float, float], ...]:
    """``creature.segments``: lo to MAX_SERVOS + 1 boxes of three positive lengths (m)."""
    hi = MAX_SERVOS + 1
    if not lo <= len(segments) <= hi:
        raise ValueError(f"creature.segments must list {lo} to {hi} boxes for a {kind}, got "
                         f"{len(segments)}")
    for i, seg in enumerate(segments):
        if len(seg) != 3 or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                    and v > 0 for v in seg):
            raise ValueError(f"creature.segments[{i}] must be three positive lengths (m), got "
                             f"{seg!r}")
    return tuple(tuple(float(v) for v in s) for s in segments)


def check_ballast(value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 <= value < 1:
        raise ValueError(f"creature.ballast must be a number in [0, 1), got {value!r}")
    return float(value)


class BodyPlan:
    """Mixin of the creature dataclasses (see the module docstring)."""

    kind: ClassVar[str]
    # every kind has these fields too: substeps, motor_time_constant, motor_torque

    def base_spec(self) -> mujoco.MjSpec:
        """The spec the world is built into (empty; an MJCF creature's own file)."""
        return mujoco.MjSpec()

    def build(self, spec: mujoco.MjSpec, start) -> None:  # pragma: no cover - abstract
        """Add the creature to ``spec`` (from ``base_spec``), its root at ``start``."""
        raise NotImplementedError

    def density_warning(self, water_density: float = WATER_DENSITY) -> str | None:
        """A ``warning:`` line when the creature is not neutrally buoyant (within 5 %)."""
        return None

    @property
    def body_names(self) -> list[str]:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def actuator_names(self) -> list[str]:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def sensor_names(self) -> list[str]:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def tip_site(self) -> str | None:
        return "tip"

    @property
    def wave_actuators(self) -> list[str]:
        """The servos, front first, whose joint angles make the creature's wave (the
        analysis's ``wave``, slip ratio and rear/front activity): every servo by default (the
        shark: its body's, not its pitching fins; the ray: its left fin's flap and bend)."""
        return self.actuator_names

    @property
    def wave_joints(self) -> list[str] | None:
        """The hinges, front first, whose angles make the wave where some of them have no
        servo (the passive ray: its left fin's flap and its sprung bend); None: the joints of
        ``wave_actuators``."""
        return None

    @property
    def brain_slots(self) -> tuple[list[int], int] | None:
        """(each servo's slot, the number of slots) of a network sized for more servos than
        this body has (a co-evolved body: its genome's length does not depend on the body), or
        None: one slot per servo, in order."""
        return None

    @property
    def root(self) -> str:
        return self.body_names[0]

    @property
    def n_actuators(self) -> int:
        return len(self.actuator_names)


class SegmentChain(BodyPlan):
    """A head-to-tail chain: bodies seg0.. (head first), servos m1.. on hinges j1.., the two eyes
    ``eye_left`` and ``eye_right`` on the head, a ``tip`` site on the tail."""

    @property
    def n_segments(self) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def body_names(self) -> list[str]:
        return [f"seg{i}" for i in range(self.n_segments)]

    @property
    def actuator_names(self) -> list[str]:
        return [f"m{i}" for i in range(1, self.n_segments)]

    @property
    def sensor_names(self) -> list[str]:
        return ["eye_left", "eye_right"]

    def add_servos(self, spec: mujoco.MjSpec) -> None:
        add_servos(spec, [f"j{i}" for i in range(1, self.n_segments)], self.actuator_names,
                   time_constant=self.motor_time_constant, torque=self.motor_torque)


def effective_inertias(spec: mujoco.MjSpec, joints: list[str]) -> list[float]:
    """I_j = 1 / (M^-1)_jj (kg m^2) of each hinge at rest, every other degree of freedom free
    (the creature floats in zero gravity); with a water of added mass already in ``spec``, its
    added inertia included (the plugin adds it to the mass matrix)."""
    if not spec.plugins:
        probe = spec.copy()
        probe.option.gravity = [0, 0, 0]
        model = probe.compile()
    else:  # MjSpec.copy leaves plugins out: compile the spec itself, then put it back
        gravity, simple = list(spec.option.gravity), [b.simple for b in spec.bodies]
        spec.option.gravity = [0, 0, 0]
        for body in spec.bodies:  # (a simple body could not hold the water's added mass)
            body.simple = 0
        try:
            model = spec.compile()
        finally:
            spec.option.gravity = gravity
            for body, s in zip(spec.bodies, simple, strict=True):
                body.simple = s
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inv = np.linalg.inv(full)
    out = []
    for name in joints:
        dof = model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]
        out.append(float(1.0 / inv[dof, dof]))
    return out


def add_servos(spec: mujoco.MjSpec, joints: list[str], names: list[str], *,
               time_constant: float, torque, inertias: list[float] | None = None) -> None:
    """Velocity servos on ``joints`` with the project's servo rule: kv_j = I_j / tau, so that
    every servo answers with the same time constant tau (docs/explanation/brains.md), torque-limited
    (``torque``: one limit for all, N m, or one per joint); ``inertias``: the joints' I_j when
    the caller has them (``effective_inertias`` of this spec), else computed here."""
    torques = [torque] * len(joints) if isinstance(torque, int | float) else list(torque)
    if inertias is None:
        inertias = effective_inertias(spec, joints)
    for joint, name, inertia, torque in zip(joints, names, inertias, torques, strict=True):
        act = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=inertia / time_constant)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-torque, torque]


def add_hinge(body: mujoco.MjsBody, name: str, axis, pos, limit_deg: float,
              degree: bool) -> None:
    limit = limit_deg if degree else math.radians(limit_deg)
    body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), pos=list(pos),
                   limited=mujoco.mjtLimited.mjLIMITED_TRUE, range=[-limit, limit])


def add_box(body: mujoco.MjsBody, name: str, size, density: float, rgba, pos=(0, 0, 0)) -> None:
    """A box of full size ``size`` (m). contype 2 / conaffinity 0: the creature touches the
    bottom (conaffinity 2) but not itself, which also keeps collision detection cheap."""
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[v / 2 for v in size],
                  pos=list(pos), density=density, rgba=list(rgba), contype=2, conaffinity=0)


def add_eyes(body: mujoco.MjsBody, positions, radius: float, density: float) -> None:
    """Two sphere eyes (geoms) with the light sensors (sites ``eye_left``, ``eye_right``) at
    their centres."""
    for name, pos in zip(("eye_left", "eye_right"), positions, strict=True):
        body.add_geom(name=f"{name}_ball", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      size=[radius, 0, 0], pos=list(pos), density=density,
                      rgba=[0.1, 0.1, 0.1, 1], contype=2, conaffinity=0)
        body.add_site(name=name, pos=list(pos), size=[0.01, 0, 0])


def subtree_bodies(model: mujoco.MjModel, root: int) -> list[int]:
    """The body ``root`` and every body below it."""
    out = []
    for b in range(model.nbody):
        a = b
        while a > 0 and a != root:
            a = model.body_parentid[a]
        if a == root:
            out.append(b)
    return out


def geom_extent(model: mujoco.MjModel, data: mujoco.MjData, g: int, axis: np.ndarray
                ) -> tuple[float, float]:
    """(min, max) of geom g's points along the world direction ``axis`` (exact for boxes,
    spheres and meshes)."""
    c = float(data.geom_xpos[g] @ axis)
    typ = model.geom_type[g]
    if typ == mujoco.mjtGeom.mjGEOM_SPHERE:
        r = float(model.geom_size[g, 0])
        return c - r, c + r
    local = data.geom_xmat[g].reshape(3, 3).T @ axis  # the axis in the geom's frame
    if typ == mujoco.mjtGeom.mjGEOM_MESH:
        m = model.geom_dataid[g]
        adr, n = model.mesh_vertadr[m], model.mesh_vertnum[m]
        s = model.mesh_vert[adr:adr + n] @ local
        return c + float(s.min()), c + float(s.max())
    half = float(np.abs(local) @ model.geom_size[g])
    return c - half, c + half


def rest_geometry(model: mujoco.MjModel, root: int) -> dict:
    """The creature at rest (qpos0): its length along the head's x axis (m, over every geom of
    the subtree of ``root``), its rear-most point (body, position in that body's frame), its
    front-most coordinate along that axis, the axis, and every joint anchor's coordinate."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    axis = data.xmat[root].reshape(3, 3)[:, 0].copy()
    lo, hi, rear = math.inf, -math.inf, None
    for b in subtree_bodies(model, root):
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]):
            a, z = geom_extent(model, data, g, axis)
            hi = max(hi, z)
            if a < lo:
                lo = a
                point = data.geom_xpos[g] + (a - float(data.geom_xpos[g] @ axis)) * axis
                rear = (b, data.xmat[b].reshape(3, 3).T @ (point - data.xpos[b]))
    return {"length": hi - lo, "rear_body": rear[0], "rear_point": rear[1], "front": hi,
            "axis": axis, "anchors": data.xanchor @ axis}


def add_chain(spec: mujoco.MjSpec, start, boxes, *, axis, ranges, density: float,
              ballast: float, eye_radius: float, eye_forward: float, eye_up: float,
              colour=(0.45, 0.5, 0.6)) -> None:
    """A head-to-tail chain of boxes (bodies seg0.., full sizes (x, y, z) in ``boxes``), hinges
    j1.. on each rear edge about ``axis`` with limits ``ranges`` (deg), eyes on the head's
    flanks (z = +-half its width, ``eye_forward`` ahead of its centre, ``eye_up`` above it), a
    ``tip`` site at the middle of the last box's rear face.

    The head is two boxes, its dorsal and ventral halves, of densities (1 -+ ballast) x
    ``density``: the head is exactly as dense as a uniform one, and its centre of mass sits
    ballast x height / 4 below its centre of buoyancy, which gives the whole chain (its hinges
    cannot roll) a righting moment in roll and pitch."""
    parent = spec.worldbody
    for i, (length, height, width) in enumerate(boxes):
        shade = [c * (1 - 0.5 * i / len(boxes)) for c in colour] + [1]
        if i == 0:
            body = parent.add_body(name="seg0", pos=list(start))
            body.add_freejoint(name="root")
            add_box(body, "box0_dorsal", (length, height / 2, width), density * (1 - ballast),
                    shade, pos=(0, height / 4, 0))
            add_box(body, "box0_ventral", (length, height / 2, width), density * (1 + ballast),
                    shade, pos=(0, -height / 4, 0))
            add_eyes(body, [[eye_forward, eye_up, side * width / 2] for side in (-1, 1)],
                     eye_radius, density)
        else:
            prev_length = boxes[i - 1][0]
            body = parent.add_body(name=f"seg{i}", pos=[-(prev_length + length) / 2, 0, 0])
            add_hinge(body, f"j{i}", axis, (length / 2, 0, 0), ranges[i - 1],
                      spec.compiler.degree)
            add_box(body, f"box{i}", (length, height, width), density, shade)
        parent = body
    parent.add_site(name="tip", pos=[-boxes[-1][0] / 2, 0, 0], size=[0.01, 0, 0])


# |lambda dt| at which an explicit integrator loses stability on a real, negative eigenvalue
EXPLICIT_BOUND = {int(mujoco.mjtIntegrator.mjINT_EULER): 2.0,
                  int(mujoco.mjtIntegrator.mjINT_RK4): 2.785}


def _inverse_mass_at_rest(model: mujoco.MjModel) -> np.ndarray:
    """(nv, nv): the inverse of the joint-space mass matrix at the model's rest pose."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return np.linalg.inv(full)


def servo_mode_rate(model: mujoco.MjModel) -> float:
    """1/s: the fastest coupled mode of the velocity servos at rest, the largest eigenvalue of
    (M^-1)_JJ diag(kv) over the actuated joints J (every other degree of freedom free). Each
    servo alone answers at kv_j (M^-1)_jj = 1 / tau; coupled through the chain the fastest
    mode is faster (2.1 / tau for the flatfish, 2.7 / tau for the eel)."""
    inv = _inverse_mass_at_rest(model)
    dofs = [model.jnt_dofadr[model.actuator_trnid[i, 0]] for i in range(model.nu)]
    kv = model.actuator_gainprm[:model.nu, 0]
    return float(np.linalg.eigvals(inv[np.ix_(dofs, dofs)] * kv[None, :]).real.max())


def spring_mode_rate(model: mujoco.MjModel) -> float:
    """rad/s: the fastest joint spring's angular frequency at rest, sqrt(k_j / I_j) with
    I_j = 1 / (M^-1)_jj (every other degree of freedom free: the fastest the spring can ring,
    e.g. the passive ray's sprung fins); 0 for a model without joint springs."""
    sprung = [j for j in range(model.njnt) if model.jnt_stiffness[j] > 0
              and model.jnt_type[j] in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                        int(mujoco.mjtJoint.mjJNT_SLIDE))]
    if not sprung:
        return 0.0
    inv = _inverse_mass_at_rest(model)
    return float(max(math.sqrt(model.jnt_stiffness[j] * inv[model.jnt_dofadr[j],
                                                            model.jnt_dofadr[j]])
                     for j in sprung))


def servo_stability(model: mujoco.MjModel) -> str | None:
    """A ``warning:`` line when the servos' fastest mode, or the joint springs' (an undamped
    oscillation), is beyond the stability of the model's explicit integrator at its timestep
    (RK4: rate x dt > 2.785; Euler: > 2), else None. Implicit integrators treat the servos'
    damping implicitly: no bound."""
    bound = EXPLICIT_BOUND.get(int(model.opt.integrator))
    if bound is None:
        return None
    x = servo_mode_rate(model) * model.opt.timestep if model.nu else 0.0
    if x > bound:
        return (f"warning: the servos' fastest coupled mode is {x / model.opt.timestep:.0f} /s, "
                f"x dt = {x:.2f} beyond the integrator's stability ({bound}): the simulation "
                "will be unstable; raise creature.motor_time_constant or creature.substeps")
    x = spring_mode_rate(model) * model.opt.timestep
    if x > bound:
        return (f"warning: the joint springs' fastest mode is {x / model.opt.timestep:.0f} "
                f"rad/s, x dt = {x:.2f} beyond the integrator's stability ({bound}): the "
                "simulation will be unstable; lower creature.bend_frequency or raise "
                "creature.substeps")
    return None
