"""``fish``: a carangiform swimmer. A stiff fore-body (head and trunk, one rigid body), then a
narrowing rear body and peduncle and a tall, thin caudal fin plate, joined by hinges about the
body's vertical axis (the world's y at rest): only the rear third bends, like a mackerel or a
jack; two eyes on the flanks of the head. Every dimension is justified in studies/body-plans/.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import mujoco

from aquaevo.creature.base import (
    WATER_DENSITY,
    SegmentChain,
    add_chain,
    check_ballast,
    check_boxes,
    check_substeps,
    positive,
)


@dataclass(frozen=True)
class FishDesign(SegmentChain):
    kind: ClassVar[str] = "fish"
    segments: tuple[tuple[float, float, float], ...] = field(default=(
        (0.40, 0.14, 0.07),
        (0.23, 0.09, 0.045),
        (0.17, 0.045, 0.03),
        (0.17, 0.34, 0.012),
    ), metadata={"unit": "m", "valid": "3-17 boxes (a shark: 3-15) of three lengths > 0",
                 "doc": "(length along x, height along y, width along z) of each box: "
                        "fore-body, rear body, peduncle, caudal fin"})
    joint_range: tuple[float, ...] = field(default=(30.0, 40.0, 50.0), metadata={
        "unit": "deg", "valid": "one per hinge, each in (0, 90]",
        "doc": "each hinge's limit either way, front first"})
    eye_radius: float = field(default=0.02, metadata={
        "unit": "m", "valid": "> 0", "doc": "radius of the two sphere eyes"})
    ballast: float = field(default=0.5, metadata={
        "unit": "-", "valid": "[0, 1)",
        "doc": "b: the fore-body's ventral half is (1 + b) x density, its dorsal (1 - b) x"})
    density: float = field(default=WATER_DENSITY, metadata={
        "unit": "kg/m^3", "valid": "> 0", "doc": "mean density of every part"})
    motor_time_constant: float = field(default=0.008, metadata={
        "unit": "s", "valid": "> 0", "doc": "each servo's response time (kv = I / tau)"})
    motor_torque: float = field(default=20.0, metadata={
        "unit": "N m", "valid": "> 0", "doc": "the servos' torque limit"})
    substeps: int | None = field(default=3, metadata={
        "unit": "-", "valid": "1-64, or unset (physics.substeps)",
        "doc": "physics steps per control step: 3 (1/180 s), at which the fish's evolved gaits "
               "meet the timestep convergence criterion"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", check_boxes(self.segments, 3, "fish"))
        ranges = tuple(self.joint_range)
        if len(ranges) != len(self.segments) - 1 or not all(
                isinstance(v, int | float) and 0 < v <= 90 for v in ranges):
            raise ValueError(f"creature.joint_range must list {len(self.segments) - 1} limits in "
                             f"(0, 90] degrees (one per hinge), got {self.joint_range!r}")
        object.__setattr__(self, "joint_range", tuple(float(v) for v in ranges))
        for name in ("eye_radius", "density", "motor_time_constant", "motor_torque"):
            object.__setattr__(self, name, positive("creature", name, getattr(self, name)))
        object.__setattr__(self, "ballast", check_ballast(self.ballast))
        check_substeps(self.substeps)

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def length(self) -> float:
        return sum(s[0] for s in self.segments)

    def build(self, spec: mujoco.MjSpec, start) -> None:
        self.build_body(spec, start)
        self.add_servos(spec)

    def build_body(self, spec: mujoco.MjSpec, start) -> None:
        head = self.segments[0]
        add_chain(spec, start, self.segments, axis=(0, 1, 0), ranges=self.joint_range,
                  density=self.density, ballast=self.ballast, eye_radius=self.eye_radius,
                  eye_forward=0.35 * head[0], eye_up=head[1] / 6, colour=(0.4, 0.55, 0.7))
