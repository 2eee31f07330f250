"""The paper's flatfish (ヒラメモデル): 4 boxes in a head-to-tail chain, 2 sphere eyes on the head,
3 one-DOF hinges between the boxes, driven by velocity servos.

World convention (the paper's PhysX one): y is up, the creature starts flat with its head along +x.
Hinge axes are along z, horizontal and across the body, so the body undulates up and down like a
ray or a flatfish. Dimensions are ours (the paper gives none): a body 0.97 m long, so that the light
5.5 m ahead is reachable in the 15 s of an episode at about half a body length per second; 4-2.5 cm
thick plates that shrink towards the tail (the paper's "all of different sizes"), the head the
widest. See docs/creature.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

WATER_DENSITY = 998.2030  # kg/m^3: every part is neutrally buoyant


@dataclass(frozen=True)
class FlatfishDesign:
    # (length along x, thickness along y, width along z) of each box, m, head first
    segments: tuple[tuple[float, float, float], ...] = (
        (0.30, 0.040, 0.40),
        (0.25, 0.035, 0.34),
        (0.22, 0.030, 0.28),
        (0.20, 0.025, 0.20),
    )
    eye_radius: float = 0.03  # m, the two equal sphere eyes
    eye_forward: float = 0.09  # m, eye centres ahead of the head's centre
    eye_spacing: float = 0.20  # m, between the eye centres, across the head
    density: float = WATER_DENSITY  # kg/m^3, of every part
    joint_range: float = 60.0  # deg, each hinge's limit either way
    motor_time_constant: float = 0.008  # s, each velocity servo's response time (sets its gain)
    motor_torque: float = 20.0  # N m, the servo's torque limit

    def __post_init__(self) -> None:
        if len(self.segments) < 2:
            raise ValueError("creature.segments must list at least two boxes")
        for i, seg in enumerate(self.segments):
            if len(seg) != 3 or not all(isinstance(v, int | float) and v > 0 for v in seg):
                raise ValueError(f"creature.segments[{i}] must be three positive lengths (m), got "
                                 f"{seg!r}")
        object.__setattr__(self, "segments", tuple(tuple(float(v) for v in s)
                                                   for s in self.segments))
        for name in ("eye_radius", "eye_spacing", "density", "joint_range",
                     "motor_time_constant", "motor_torque"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"creature.{name} must be a finite number > 0, got {v!r}")
        if not 0 < self.joint_range <= 180:
            raise ValueError(f"creature.joint_range must be in (0, 180] degrees, got "
                             f"{self.joint_range!r}")

    @property
    def n_actuators(self) -> int:
        return len(self.segments) - 1

    @property
    def length(self) -> float:
        return sum(s[0] for s in self.segments)

    @property
    def sensor_names(self) -> list[str]:
        return ["eye_left", "eye_right"]

    @property
    def body_names(self) -> list[str]:
        return [f"seg{i}" for i in range(len(self.segments))]


def add_flatfish(spec: mujoco.MjSpec, design: FlatfishDesign, start=(0.0, 5.0, 0.0)) -> None:
    """Add the flatfish to ``spec``: head body ``seg0`` (free) at ``start``, bodies seg1..,
    hinges j1.., velocity servos m1.. (head to tail), eye geoms and sensor sites on the head."""
    limit = design.joint_range if spec.compiler.degree else math.radians(design.joint_range)
    parent = spec.worldbody
    for i, (length, thick, width) in enumerate(design.segments):
        if i == 0:
            body = parent.add_body(name="seg0", pos=list(start))
            body.add_freejoint(name="root")
        else:
            prev_length = design.segments[i - 1][0]
            # the joint sits on the rear edge of the parent, the front edge of this box
            body = parent.add_body(name=f"seg{i}", pos=[-(prev_length + length) / 2, 0, 0])
            body.add_joint(name=f"j{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                           pos=[length / 2, 0, 0], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                           range=[-limit, limit])
        # contype 2 / conaffinity 0: the creature touches the bottom (conaffinity 2) but not
        # itself (no pair of its geoms matches), which also keeps collision detection cheap
        body.add_geom(name=f"box{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[length / 2, thick / 2, width / 2], density=design.density,
                      rgba=[0.75, 0.55 - 0.08 * i, 0.35, 1], contype=2, conaffinity=0)
        if i == 0:
            for side, name in ((-1, "eye_left"), (1, "eye_right")):
                pos = [design.eye_forward, thick / 2, side * design.eye_spacing / 2]
                body.add_geom(name=f"{name}_ball", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                              size=[design.eye_radius, 0, 0], pos=pos, density=design.density,
                              rgba=[0.1, 0.1, 0.1, 1], contype=2, conaffinity=0)
                body.add_site(name=name, pos=pos, size=[0.01, 0, 0])
        parent = body
    for i, kv in enumerate(servo_gains(spec, design), start=1):
        act = spec.add_actuator(name=f"m{i}", target=f"j{i}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=kv)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-design.motor_torque, design.motor_torque]


def servo_gains(spec: mujoco.MjSpec, design: FlatfishDesign) -> list[float]:
    """Velocity gains kv_i = I_i / tau (N m s/rad): every servo answers with the same time constant
    tau, I_i = 1 / (M^-1)_ii being hinge i's effective inertia at rest with every other degree of
    freedom free (the creature floats).

    One gain for all joints does not work: the tail's effective inertia is a quarter of the head
    joint's, and a velocity servo that saturates its torque limit loses its implicit damping (MuJoCo
    linearises a clamped actuator as constant), so it chatters bang-bang once dt > 2 I_i / kv_i.
    With kv_i = I_i / tau that bound is dt < 2 tau for every joint alike."""
    probe = spec.copy()
    probe.option.gravity = [0, 0, 0]
    model = probe.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inv = np.linalg.inv(full)
    gains = []
    for i in range(1, len(design.segments)):
        dof = model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"j{i}")]
        gains.append(float(1.0 / inv[dof, dof] / design.motor_time_constant))
    return gains
