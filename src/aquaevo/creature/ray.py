"""``ray``: a mobuliform swimmer. A flat, wide body (a box, its ventral half ballasted) and two
pectoral fins along its flanks, each a thin plate in two parts: the front part flaps about the
body's long axis at the fin's root (a servo each), the rear part bends about the span behind it,
so that each fin carries a travelling wave along its chord (a flap with a bend that lags it): a
heaving plate whose rear part meets the water at an incidence, which makes thrust (its trailing
edge sheds the water's momentum, its faces push at an incidence). A fin hinged along the body axis
only would flap and push nothing forward but its edge's Knoller-Betz share. The bend is passive
by default (``bend = "passive"``): a torsional spring, a flexible fin, whose lag the water and
the flap alone make, as in the rays' own fins; ``bend = "active"`` gives it a servo of its own,
a ray of four servos. It steers with its fins alone: both together pitch and heave it,
one against the other rolls and turns it. Two eyes on its back at the front. Every dimension is
justified in studies/body-plans/.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import mujoco

from aquaevo.creature.base import (
    WATER_DENSITY,
    BodyPlan,
    add_box,
    add_eyes,
    add_hinge,
    add_servos,
    check_ballast,
    check_substeps,
    positive,
)

SIDES = (("left", -1.0), ("right", 1.0))  # the head's left is -z (as every creature's)


def _three(name: str, value) -> tuple[float, float, float]:
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 3:
        raise ValueError(f"creature.{name} must be three positive lengths (m), got {value!r}")
    return tuple(positive("creature", name, v) for v in value)


@dataclass(frozen=True)
class RayDesign(BodyPlan):
    kind: ClassVar[str] = "ray"
    body: tuple[float, float, float] = field(default=(0.45, 0.06, 0.26), metadata={
        "unit": "m", "valid": "three lengths > 0", "doc": "length x, height y, width z"})
    fin: tuple[float, float, float] = field(default=(0.36, 0.01, 0.30), metadata={
        "unit": "m", "valid": "three lengths > 0, the chord within the body's length, the "
                              "thickness within its height",
        "doc": "each pectoral fin: chord x, thickness y, span z"})
    fin_split: float = field(default=0.4, metadata={
        "unit": "-", "valid": "[0.1, 0.9]", "doc": "the front part's share of the fin's chord"})
    flap_range: float = field(default=40.0, metadata={
        "unit": "deg", "valid": "(0, 90]",
        "doc": "the flap's limit either way, about the body's long axis at the fin's root"})
    bend_range: float = field(default=40.0, metadata={
        "unit": "deg", "valid": "(0, 90]",
        "doc": "the rear part's limit either way, about the span behind the front part"})
    bend: str = field(default="passive", metadata={
        "unit": "-", "valid": '"passive" or "active"',
        "doc": "passive: no servo, a torsional spring whose stiffness gives the rear part the "
               "natural frequency bend_frequency about its hinge (its own inertia, k = I (2 pi "
               "f)^2): a flexible fin, whose chordwise wave the flap alone drives; active: a "
               "servo on each bend"})
    bend_frequency: float = field(default=3.0, metadata={
        "unit": "Hz", "valid": "> 0", "doc": "the passive bend's natural frequency (bend = "
                                             "\"passive\" only)"})
    eye_radius: float = field(default=0.02, metadata={
        "unit": "m", "valid": "> 0, at most 0.15 x the body's length",
        "doc": "radius of the two sphere eyes"})
    ballast: float = field(default=0.5, metadata={
        "unit": "-", "valid": "[0, 1)",
        "doc": "b: the body's ventral half is (1 + b) x density, its dorsal (1 - b) x"})
    density: float = field(default=WATER_DENSITY, metadata={
        "unit": "kg/m^3", "valid": "> 0", "doc": "mean density of every part"})
    motor_time_constant: float = field(default=0.008, metadata={
        "unit": "s", "valid": "> 0", "doc": "each servo's response time (kv = I / tau)"})
    motor_torque: float = field(default=20.0, metadata={
        "unit": "N m", "valid": "> 0", "doc": "the servos' torque limit"})
    substeps: int | None = field(default=4, metadata={
        "unit": "-", "valid": "1-64, or unset (physics.substeps)",
        "doc": "physics steps per control step: 4 (1/240 s), at which the ray's evolved gaits, "
               "its fins riding their stops, meet the timestep convergence criterion"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "body", _three("body", self.body))
        object.__setattr__(self, "fin", _three("fin", self.fin))
        if self.fin[0] > self.body[0]:
            raise ValueError(f"creature.fin's chord ({self.fin[0]} m) must fit along the body "
                             f"(creature.body's length, {self.body[0]} m)")
        if self.fin[1] > self.body[1]:
            raise ValueError(f"creature.fin's thickness ({self.fin[1]} m) must not exceed the "
                             f"body's height ({self.body[1]} m)")
        split = self.fin_split
        if isinstance(split, bool) or not isinstance(split, int | float) or not 0.1 <= split <= 0.9:
            raise ValueError(f"creature.fin_split must be a number in [0.1, 0.9] (the front "
                             f"part's share of the chord), got {split!r}")
        object.__setattr__(self, "fin_split", float(split))
        for name in ("flap_range", "bend_range"):
            value = positive("creature", name, getattr(self, name))
            if value > 90:
                raise ValueError(f"creature.{name} must be in (0, 90] degrees, got {value!r}")
            object.__setattr__(self, name, value)
        if self.bend not in ("active", "passive"):
            raise ValueError(f"creature.bend must be \"active\" (a servo on each fin's rear "
                             f"part) or \"passive\" (a spring), got {self.bend!r}")
        for name in ("eye_radius", "density", "motor_time_constant", "motor_torque",
                     "bend_frequency"):
            object.__setattr__(self, name, positive("creature", name, getattr(self, name)))
        if self.eye_radius > 0.15 * self.body[0]:  # the eyes, 0.35 L ahead, stay on the body
            raise ValueError(f"creature.eye_radius must be at most 0.15 x the body's length "
                             f"({0.15 * self.body[0]:.3f} m), got {self.eye_radius!r}")
        object.__setattr__(self, "ballast", check_ballast(self.ballast))
        check_substeps(self.substeps)

    @property
    def body_names(self) -> list[str]:
        return ["disc"] + [f"fin_{side}{part}" for side, _ in SIDES for part in ("", "_rear")]

    @property
    def actuator_names(self) -> list[str]:
        dofs = ("flap", "bend") if self.bend == "active" else ("flap",)
        return [f"m_{dof}_{side}" for side, _ in SIDES for dof in dofs]

    @property
    def wave_actuators(self) -> list[str]:
        """The left fin's flap, then its bend (where a servo drives it): the wave along its
        chord."""
        return ["m_flap_left", "m_bend_left"] if self.bend == "active" else ["m_flap_left"]

    @property
    def wave_joints(self) -> list[str] | None:
        """With a passive bend, the left fin's flap and bend hinges (the bend has no servo);
        None otherwise (the wave servos' joints)."""
        return None if self.bend == "active" else ["j_flap_left", "j_bend_left"]

    @property
    def bend_stiffness(self) -> float:
        """N m/rad: the passive rear part's spring, k = I (2 pi f)^2 with I its inertia about
        its hinge (a box of the rear chord c and thickness t: m (c^2 / 3 + t^2 / 12))."""
        chord, thickness, span = self.fin
        rear = (1 - self.fin_split) * chord
        mass = self.density * rear * thickness * span
        inertia = mass * (rear ** 2 / 3 + thickness ** 2 / 12)
        return inertia * (2 * math.pi * self.bend_frequency) ** 2

    @property
    def sensor_names(self) -> list[str]:
        return ["eye_left", "eye_right"]

    @property
    def length(self) -> float:
        return self.body[0]

    def build(self, spec: mujoco.MjSpec, start) -> None:
        length, height, width = self.body
        chord, thickness, span = self.fin
        front, rear = self.fin_split * chord, (1 - self.fin_split) * chord
        colour = (0.5, 0.45, 0.4, 1)
        disc = spec.worldbody.add_body(name="disc", pos=list(start))
        disc.add_freejoint(name="root")
        add_box(disc, "disc_dorsal", (length, height / 2, width), self.density * (1 - self.ballast),
                colour, pos=(0, height / 4, 0))
        add_box(disc, "disc_ventral", (length, height / 2, width),
                self.density * (1 + self.ballast), colour, pos=(0, -height / 4, 0))
        add_eyes(disc, [[0.35 * length, height / 2, side * width / 4] for _, side in SIDES],
                 self.eye_radius, self.density)
        joints = []
        for side, sign in SIDES:
            # the front part, its leading edge at the fin's; the chord centred on the body
            fin = disc.add_body(name=f"fin_{side}",
                                pos=[(chord - front) / 2, 0, sign * (width + span) / 2])
            # (mirrored: a positive flap lifts either fin's tip)
            add_hinge(fin, f"j_flap_{side}", (-sign, 0, 0), (0, 0, -sign * span / 2),
                      self.flap_range, spec.compiler.degree)
            add_box(fin, f"fin_{side}", (front, thickness, span), self.density,
                    (0.45, 0.4, 0.35, 1))
            back = fin.add_body(name=f"fin_{side}_rear", pos=[-(front + rear) / 2, 0, 0])
            # (about -z: a positive bend raises the trailing edge, as a positive flap the tip)
            add_hinge(back, f"j_bend_{side}", (0, 0, -1), (rear / 2, 0, 0), self.bend_range,
                      spec.compiler.degree)
            add_box(back, f"fin_{side}_rear", (rear, thickness, span), self.density,
                    (0.4, 0.35, 0.3, 1))
            joints.append(f"j_flap_{side}")
            if self.bend == "active":
                joints.append(f"j_bend_{side}")
            else:
                spec.joint(f"j_bend_{side}").stiffness = [self.bend_stiffness, 0, 0]
        # the tip: the left fin's outer trailing corner (its largest excursion)
        spec.body("fin_left_rear").add_site(name="tip", pos=[-rear / 2, 0, -span / 2],
                                            size=[0.01, 0, 0])
        add_servos(spec, joints, self.actuator_names, time_constant=self.motor_time_constant,
                   torque=self.motor_torque)
