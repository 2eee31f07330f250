"""``eel``: an anguilliform swimmer. A long, slender chain of boxes whose hinges turn about the
body's vertical axis (the world's y at rest), so the whole body undulates sideways, like an eel or
a lamprey; two eyes on the flanks of the head. Every dimension is justified in studies/body-plans/.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import mujoco

from aquaevo.creature.base import (
    MAX_SERVOS,
    WATER_DENSITY,
    SegmentChain,
    add_chain,
    check_ballast,
    check_substeps,
    positive,
)


@dataclass(frozen=True)
class EelDesign(SegmentChain):
    kind: ClassVar[str] = "eel"
    segments: int = field(default=6, metadata={
        "unit": "-", "valid": "6-17", "doc": "boxes, head first (segments - 1 hinges)"})
    body_length: float = field(default=1.0, metadata={
        "unit": "m", "valid": "> 0",
        "doc": "head to tail tip, split equally among the segments"})
    height: float = field(default=0.08, metadata={
        "unit": "m", "valid": "> 0",
        "doc": "dorsoventral (y) height of the head, median fins included"})
    tail_height: float = field(default=0.08, metadata={
        "unit": "m", "valid": "> 0", "doc": "height of the last segment; linear in between"})
    width: float = field(default=0.03, metadata={
        "unit": "m", "valid": "> 0", "doc": "lateral (z) thickness of the head"})
    tail_width: float = field(default=0.015, metadata={
        "unit": "m", "valid": "> 0", "doc": "width of the last segment; linear in between"})
    joint_range: float = field(default=40.0, metadata={
        "unit": "deg", "valid": "(0, 90]", "doc": "the rear-most hinge's limit either way"})
    front_joint_range: float = field(default=40.0, metadata={
        "unit": "deg", "valid": "(0, 90]",
        "doc": "the front-most hinge's limit either way; linear in between"})
    eye_radius: float = field(default=0.02, metadata={
        "unit": "m", "valid": "> 0", "doc": "radius of the two sphere eyes"})
    ballast: float = field(default=0.5, metadata={
        "unit": "-", "valid": "[0, 1)",
        "doc": "b: the head's ventral half is (1 + b) x density, its dorsal (1 - b) x"})
    density: float = field(default=WATER_DENSITY, metadata={
        "unit": "kg/m^3", "valid": "> 0", "doc": "mean density of every segment"})
    motor_time_constant: float = field(default=0.008, metadata={
        "unit": "s", "valid": "> 0", "doc": "each servo's response time (kv = I / tau)"})
    motor_torque: float = field(default=20.0, metadata={
        "unit": "N m", "valid": "> 0", "doc": "the servos' torque limit"})
    substeps: int | None = field(default=3, metadata={
        "unit": "-", "valid": "1-64, or unset (physics.substeps)",
        "doc": "physics steps per control step: 3 (1/180 s), since the chain's fastest coupled "
               "servo mode, 2.67 / tau, is beyond RK4's stability at 1/120 s"})

    def __post_init__(self) -> None:
        n = self.segments
        if isinstance(n, bool) or not isinstance(n, int) or not 6 <= n <= MAX_SERVOS + 1:
            raise ValueError(f"creature.segments must be an integer in [6, {MAX_SERVOS + 1}] "
                             f"for an eel, got {n!r}")
        for name in ("body_length", "height", "tail_height", "width", "tail_width", "joint_range",
                     "front_joint_range",
                     "eye_radius", "density", "motor_time_constant", "motor_torque"):
            object.__setattr__(self, name, positive("creature", name, getattr(self, name)))
        for name in ("joint_range", "front_joint_range"):
            if getattr(self, name) > 90:
                raise ValueError(f"creature.{name} must be in (0, 90] degrees, got "
                                 f"{getattr(self, name)!r}")
        object.__setattr__(self, "ballast", check_ballast(self.ballast))
        check_substeps(self.substeps)

    @property
    def boxes(self) -> list[tuple[float, float, float]]:
        n, seg = self.segments, self.body_length / self.segments
        return [(seg, self.height + (self.tail_height - self.height) * i / (n - 1),
                 self.width + (self.tail_width - self.width) * i / (n - 1)) for i in range(n)]

    @property
    def n_segments(self) -> int:
        return self.segments

    @property
    def ranges(self) -> list[float]:
        """deg: each hinge's limit, front first."""
        n = self.segments - 1
        return [self.front_joint_range + (self.joint_range - self.front_joint_range) * i / (n - 1)
                for i in range(n)]

    @property
    def length(self) -> float:
        return self.body_length




    def build(self, spec: mujoco.MjSpec, start) -> None:
        seg = self.body_length / self.segments
        add_chain(spec, start, self.boxes, axis=(0, 1, 0),
                  ranges=self.ranges, density=self.density,
                  ballast=self.ballast, eye_radius=self.eye_radius, eye_forward=0.3 * seg,
                  eye_up=self.height / 4, colour=(0.45, 0.45, 0.3))
        self.add_servos(spec)
