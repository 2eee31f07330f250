"""The paper's flatfish (ヒラメモデル): 4 boxes in a head-to-tail chain, 2 sphere eyes on the head,
3 one-DOF hinges between the boxes, driven by velocity servos.

World convention (the paper's PhysX one): y is up, the creature starts flat with its head along +x.
Hinge axes are along z, horizontal and across the body, so the body undulates up and down like a
ray or a flatfish. Dimensions are ours (the paper gives none): a body 0.97 m long, so that the light
5.5 m ahead is reachable in the 15 s of an episode at about half a body length per second; 4-2.5 cm
thick plates that shrink towards the tail (the paper's "all of different sizes"), the head the
widest. See docs/reference/creatures.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import mujoco

from aquaevo.creature.base import (
    WATER_DENSITY,
    SegmentChain,
    add_box,
    add_eyes,
    add_hinge,
    check_boxes,
    check_substeps,
    positive,
)


@dataclass(frozen=True)
class FlatfishDesign(SegmentChain):
    kind: ClassVar[str] = "flatfish"
    segments: tuple[tuple[float, float, float], ...] = field(default=(
        (0.30, 0.040, 0.40),
        (0.25, 0.035, 0.34),
        (0.22, 0.030, 0.28),
        (0.20, 0.025, 0.20),
    ), metadata={"unit": "m", "valid": "2-17 boxes of three lengths > 0",
                 "doc": "(length along x, thickness along y, width along z) of each box, head "
                        "first"})
    eye_radius: float = field(default=0.03, metadata={
        "unit": "m", "valid": "> 0", "doc": "radius of the two equal sphere eyes"})
    eye_forward: float = field(default=0.09, metadata={
        "unit": "m", "valid": "a number", "doc": "eye centres ahead of the head's centre"})
    eye_spacing: float = field(default=0.20, metadata={
        "unit": "m", "valid": "> 0", "doc": "between the eye centres, across the head"})
    density: float = field(default=WATER_DENSITY, metadata={
        "unit": "kg/m^3", "valid": "> 0", "doc": "of every part"})
    joint_range: float = field(default=60.0, metadata={
        "unit": "deg", "valid": "(0, 180]", "doc": "each hinge's limit either way"})
    motor_time_constant: float = field(default=0.008, metadata={
        "unit": "s", "valid": "> 0",
        "doc": "each velocity servo's response time (sets its gain: kv = I / tau)"})
    motor_torque: float = field(default=20.0, metadata={
        "unit": "N m", "valid": "> 0", "doc": "the servo's torque limit"})
    substeps: int | None = field(default=None, metadata={
        "unit": "-", "valid": "1-64, or unset",
        "doc": "physics steps per control step; unset: physics.substeps"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", check_boxes(self.segments, 2, "flatfish"))
        for name in ("eye_radius", "eye_spacing", "density", "joint_range",
                     "motor_time_constant", "motor_torque"):
            positive("creature", name, getattr(self, name))
        if not 0 < self.joint_range <= 180:
            raise ValueError(f"creature.joint_range must be in (0, 180] degrees, got "
                             f"{self.joint_range!r}")
        check_substeps(self.substeps)

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def length(self) -> float:
        return sum(s[0] for s in self.segments)




    def build(self, spec: mujoco.MjSpec, start) -> None:
        add_flatfish(spec, self, start)


def add_flatfish(spec: mujoco.MjSpec, design: FlatfishDesign, start=(0.0, 5.0, 0.0)) -> None:
    """Add the flatfish to ``spec``: head body ``seg0`` (free) at ``start``, bodies seg1..,
    hinges j1.., velocity servos m1.. (head to tail), eye geoms and sensor sites on the head, a
    site ``tip`` at the middle of the tail's rear edge."""
    parent = spec.worldbody
    for i, (length, thick, width) in enumerate(design.segments):
        if i == 0:
            body = parent.add_body(name="seg0", pos=list(start))
            body.add_freejoint(name="root")
        else:
            prev_length = design.segments[i - 1][0]
            # the joint sits on the rear edge of the parent, the front edge of this box
            body = parent.add_body(name=f"seg{i}", pos=[-(prev_length + length) / 2, 0, 0])
            add_hinge(body, f"j{i}", (0, 0, 1), (length / 2, 0, 0), design.joint_range,
                      spec.compiler.degree)
        add_box(body, f"box{i}", (length, thick, width), design.density,
                (0.75, 0.55 - 0.08 * i, 0.35, 1))
        if i == 0:
            add_eyes(body, [[design.eye_forward, thick / 2, side * design.eye_spacing / 2]
                            for side in (-1, 1)], design.eye_radius, design.density)
        parent = body
    parent.add_site(name="tip", pos=[-design.segments[-1][0] / 2, 0, 0], size=[0.01, 0, 0])
    design.add_servos(spec)
