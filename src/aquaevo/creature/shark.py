"""``shark``: the fish's body (``aquaevo.creature.fish``, unchanged) with two pectoral fins that
pitch, hinged about the body's lateral axis (the world's z at rest) like a shark's pectoral fins
or a submarine's bow planes, so that it steers in both planes: its tail turns it (the fish's
three hinges about the vertical axis) and its fins pitch it and lift it up or down. It keeps the
fish's ballast, so a righting moment in roll and in pitch, which the fins work against when they
dive it. Every dimension is justified in studies/body-plans/.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import mujoco

from aquaevo.creature.base import MAX_SERVOS, add_box, add_hinge, add_servos, positive
from aquaevo.creature.fish import FishDesign

SIDES = (("left", -1.0), ("right", 1.0))  # eye_left is on the -z flank (add_chain)


@dataclass(frozen=True)
class SharkDesign(FishDesign):
    kind: ClassVar[str] = "shark"
    fin: tuple[float, float, float] = field(default=(0.10, 0.008, 0.22), metadata={
        "unit": "m", "valid": "three lengths > 0, fitting on the fore-body's flank",
        "doc": "each pectoral fin, a plate: (chord along x, thickness along y, span along z)"})
    fin_forward: float = field(default=0.10, metadata={
        "unit": "m", "valid": "the fin's root on the fore-body's flank, clear of the eye",
        "doc": "the fin root's position forward of the fore-body's centre (negative: behind "
               "it)"})
    fin_up: float = field(default=-0.03, metadata={
        "unit": "m", "valid": "the fin's root on the fore-body's flank, clear of the eye",
        "doc": "the fin root's position above the fore-body's centre (negative: below it)"})
    fin_range: float = field(default=45.0, metadata={
        "unit": "deg", "valid": "(0, 90]",
        "doc": "the fin's limit either way, about the lateral axis at its quarter chord"})
    ballast: float = field(default=0.3, metadata={
        "unit": "-", "valid": "[0, 1)",
        "doc": "b: the fore-body's ventral half is (1 + b) x density, its dorsal (1 - b) x; "
               "lighter than the fish's, so that the fins can pitch it"})

    def __post_init__(self) -> None:
        super().__post_init__()
        fin = tuple(self.fin)
        if len(fin) != 3:
            raise ValueError(f"creature.fin must be three positive lengths (m): chord, "
                             f"thickness, span, got {self.fin!r}")
        object.__setattr__(self, "fin", tuple(positive("creature", "fin", v) for v in fin))
        if len(self.segments) - 1 + len(SIDES) > MAX_SERVOS:
            raise ValueError(f"creature.segments must list at most {MAX_SERVOS - 1} boxes for a "
                             f"shark (its hinges and two fins within the brain's {MAX_SERVOS} "
                             f"servos), got {len(self.segments)}")
        head = self.segments[0]
        chord, thickness, _ = self.fin
        if chord > head[0] or thickness > head[1]:
            raise ValueError(f"creature.fin ({self.fin!r}) must fit on the fore-body's flank: "
                             f"its chord within the fore-body's length {head[0]} m, its "
                             f"thickness within its height {head[1]} m")
        for name, half, own in (("fin_forward", head[0] / 2, chord / 2),
                                ("fin_up", head[1] / 2, thickness / 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    not abs(value) <= half - own:
                raise ValueError(f"creature.{name} must put the fin's root on the fore-body's "
                                 f"flank (|{name}| <= {half - own:.3f} m for these sizes), got "
                                 f"{value!r}")
            object.__setattr__(self, name, float(value))
        # the fins clear the eyes (the fish's: 0.35 L ahead, h/6 up, on the flanks)
        eye = (0.35 * head[0], head[1] / 6, head[2] / 2)
        near = (min(max(eye[0], self.fin_forward - chord / 2), self.fin_forward + chord / 2),
                min(max(eye[1], self.fin_up - thickness / 2), self.fin_up + thickness / 2),
                head[2] / 2)
        if sum((a - b) ** 2 for a, b in zip(eye, near, strict=True)) < self.eye_radius ** 2:
            raise ValueError(f"creature.fin_forward / fin_up put the fin through the eye (at "
                             f"{eye[0]:.3f} m forward, {eye[1]:.3f} m up, radius "
                             f"{self.eye_radius} m): move the fin behind or below it")
        object.__setattr__(self, "fin_range", positive("creature", "fin_range", self.fin_range))
        if self.fin_range > 90:
            raise ValueError(f"creature.fin_range must be in (0, 90] degrees, got "
                             f"{self.fin_range!r}")

    @property
    def body_names(self) -> list[str]:
        return super().body_names + [f"fin_{side}" for side, _ in SIDES]

    @property
    def actuator_names(self) -> list[str]:
        return super().actuator_names + [f"m_fin_{side}" for side, _ in SIDES]

    @property
    def wave_actuators(self) -> list[str]:
        """The body's servos (the fins' pitch is no part of its wave)."""
        return super().actuator_names

    def build_body(self, spec: mujoco.MjSpec, start) -> None:
        super().build_body(spec, start)  # the fish
        chord, thickness, span = self.fin
        head = spec.body("seg0")
        width = self.segments[0][2]
        for side, sign in SIDES:
            fin = head.add_body(name=f"fin_{side}",
                                pos=[self.fin_forward, self.fin_up, sign * (width + span) / 2])
            add_hinge(fin, f"j_fin_{side}", (0, 0, 1), (chord / 4, 0, 0), self.fin_range,
                      spec.compiler.degree)
            add_box(fin, f"fin_{side}", (chord, thickness, span), self.density,
                    (0.35, 0.45, 0.6, 1))

    def add_servos(self, spec: mujoco.MjSpec) -> None:
        """The fish's three, then the fins' (the servo rule's inertias with the fins on)."""
        joints = [f"j{i}" for i in range(1, self.n_segments)] + \
            [f"j_fin_{side}" for side, _ in SIDES]
        add_servos(spec, joints, self.actuator_names, time_constant=self.motor_time_constant,
                   torque=self.motor_torque)
