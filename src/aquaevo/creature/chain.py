"""``chain``: a parametric body plan that spans the built-ins. A head and 2-8 segments, each box
its own length, height and width, each joint bending the body sideways (``lateral``: a hinge
about the body's vertical axis, as the eel's and the fish's) or up and down (``vertical``: about
its lateral axis, as the flatfish's), each with its own range; optionally a caudal fin (a thin
plate fixed behind the last segment) and two pectoral fins that pitch (the shark's, on the
head). The eyes are on the head; the head is ballasted (a righting moment in roll and pitch).

Fair across bodies (for a body evolved with its brain): ``volume`` scales every length so that
the whole body, fins and eyes included, has that volume (so the same mass: every part is as dense
as the water), and each servo's torque limit is ``motor_torque_per_area`` times the smaller of
the two faces its hinge joins (Sims 1994: a muscle's strength grows as its cross-section). A body
that cannot be built (the eyes off the head, the pectoral fins through the eyes) is refused with
one error naming the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import mujoco

from aquaevo.creature.base import (
    WATER_DENSITY,
    SegmentChain,
    add_box,
    add_eyes,
    add_hinge,
    add_servos,
    check_ballast,
    check_substeps,
    effective_inertias,
    positive,
)

# how a joint bends the body, and the hinge axis in the body frame at rest
BENDING = {"lateral": (0.0, 1.0, 0.0), "vertical": (0.0, 0.0, 1.0)}
MIN_SEGMENTS, MAX_SEGMENTS = 2, 8
SIDES = (("left", -1.0), ("right", 1.0))  # eye_left is on the -z flank


def _lengths(owner: str, value, n: int) -> tuple[float, ...]:
    v = tuple(value) if isinstance(value, list | tuple) else None
    if v is None or len(v) != n:
        raise ValueError(f"creature.{owner} must be {n} lengths (m), got {value!r}")
    return tuple(positive("creature", owner, x) for x in v)


@dataclass(frozen=True)
class ChainDesign(SegmentChain):
    kind: ClassVar[str] = "chain"
    head: tuple[float, float, float] = field(default=(0.30, 0.12, 0.06), metadata={
        "unit": "m", "valid": "three lengths > 0",
        "doc": "the head's (length along x, height along y, width along z); it carries the "
               "eyes"})
    segments: tuple[tuple[float, float, float], ...] = field(default=(
        (0.20, 0.09, 0.045), (0.15, 0.06, 0.03), (0.12, 0.04, 0.02)), metadata={
        "unit": "m", "valid": "2-8 boxes of three lengths > 0",
        "doc": "the segments behind the head, front first, each (length, height, width)"})
    bending: tuple[str, ...] = field(default=("lateral", "lateral", "lateral"), metadata={
        "unit": "-", "valid": 'one per joint, each "lateral" or "vertical"',
        "doc": "per joint (one in front of each segment): lateral (bends sideways) or vertical "
               "(up and down)"})
    joint_range: tuple[float, ...] = field(default=(30.0, 40.0, 50.0), metadata={
        "unit": "deg", "valid": "one per joint, each in (0, 90]",
        "doc": "each hinge's limit either way"})
    joint_spring: tuple[float, ...] = field(default=(), metadata={
        "unit": "Hz", "valid": "empty, or one per joint, each >= 0",
        "doc": "per joint, front first: 0, a servo drives it; f > 0, a passive hinge (no servo) "
               "on a torsional spring k = I (2 pi f)^2 of natural frequency f, I = 1 / "
               "(M^-1)_jj the hinge's inertia at rest with every other degree of freedom free, "
               "in the water the body swims in (its added mass included where the water has "
               "it: the servos' rule), so that the spring's rate 2 pi f is bounded by "
               "construction; empty: a servo on every joint"})
    caudal_fin: tuple[float, float] = field(default=(0.10, 0.24), metadata={
        "unit": "m", "valid": "two lengths > 0, or [0, 0] for none",
        "doc": "a plate fixed behind the last segment: (length along x, height along y)"})
    fin_thickness: float = field(default=0.01, metadata={
        "unit": "m", "valid": "> 0", "doc": "of every fin plate"})
    pectoral_fin: tuple[float, float] = field(default=(0.0, 0.0), metadata={
        "unit": "m", "valid": "two lengths > 0, or [0, 0] for none",
        "doc": "two fins on the head's flanks that pitch (the shark's): (chord, span)"})
    pectoral_range: float = field(default=45.0, metadata={
        "unit": "deg", "valid": "(0, 90]", "doc": "the pectoral fins' limit either way"})
    volume: float | None = field(default=None, metadata={
        "unit": "m^3", "valid": "> 0, or unset",
        "doc": "every length (fins and eyes included) scaled so that the body has this volume; "
               "unset: the sizes as given"})
    eye_radius: float = field(default=0.02, metadata={
        "unit": "m", "valid": "> 0, the eyes on the head", "doc": "radius of the two sphere eyes"})
    ballast: float = field(default=0.5, metadata={
        "unit": "-", "valid": "[0, 1)",
        "doc": "b: the head's ventral half is (1 + b) x density, its dorsal (1 - b) x"})
    density: float = field(default=WATER_DENSITY, metadata={
        "unit": "kg/m^3", "valid": "> 0", "doc": "of every part"})
    motor_time_constant: float = field(default=0.008, metadata={
        "unit": "s", "valid": "> 0", "doc": "each servo's response time (kv = I / tau)"})
    motor_torque_per_area: float = field(default=5000.0, metadata={
        "unit": "N m/m^2", "valid": "> 0",
        "doc": "a servo's torque limit per m^2 of the smaller face its hinge joins: 5,000 gives "
               "the fish's first hinge (rear body 0.09 x 0.045 m) its 20 N m"})
    substeps: int | None = field(default=4, metadata={
        "unit": "-", "valid": "1-64, or unset (physics.substeps)",
        "doc": "physics steps per control step: 4 (1/240 s), at which evolved bodies, their "
               "rear joints pushed past their stops by the water, meet the timestep "
               "convergence criterion"})
    padded_brain: bool = field(default=False, metadata={
        "unit": "-", "doc": "the brain is sized for the largest chain (8 joints and the pectoral "
                            "fins: 10 servo slots; joint i in slot i - 1, the fins in slots 8 "
                            "and 9), so that every chain's genome has one length (a body "
                            "evolved with its brain); false: one slot per servo"})
    segments_bounds: tuple[int, int] = field(default=(MIN_SEGMENTS, MAX_SEGMENTS), metadata={
        "unit": "-", "valid": "lo <= hi within [2, 8]",
        "doc": "a body genome's bounds ([morphology] evolve = true): segments behind the head"})
    length_bounds: tuple[float, float] = field(default=(0.05, 0.40), metadata={
        "unit": "m", "valid": "0 < lo <= hi",
        "doc": "a body genome's bounds: each box's length (before the body is scaled to its "
               "volume)"})
    height_bounds: tuple[float, float] = field(default=(0.02, 0.20), metadata={
        "unit": "m", "valid": "0 < lo <= hi", "doc": "a body genome's bounds: each box's height"})
    width_bounds: tuple[float, float] = field(default=(0.01, 0.10), metadata={
        "unit": "m", "valid": "0 < lo <= hi", "doc": "a body genome's bounds: each box's width"})
    joint_range_bounds: tuple[float, float] = field(default=(10.0, 60.0), metadata={
        "unit": "deg", "valid": "0 < lo <= hi <= 90",
        "doc": "a body genome's bounds: each joint's range"})
    caudal_fin_bounds: tuple[tuple[float, float], tuple[float, float]] = field(
        default=((0.02, 0.20), (0.05, 0.40)), metadata={
            "unit": "m", "valid": "two [lo, hi], 0 < lo <= hi",
            "doc": "a body genome's bounds: the caudal fin's length and height"})
    pectoral_fin_bounds: tuple[tuple[float, float], tuple[float, float]] = field(
        default=((0.03, 0.15), (0.05, 0.30)), metadata={
            "unit": "m", "valid": "two [lo, hi], 0 < lo <= hi",
            "doc": "a body genome's bounds: the pectoral fins' chord and span"})
    fin_share_max: float | None = field(default=None, metadata={
        "unit": "-", "valid": "in (0, 1), or unset",
        "doc": "the fins' largest share of an evolved body's volume (ChainGenome shrinks a "
               "body's fin plates, their planform alike, to it; the default chain's fins are "
               "7 %); unset: no limit"})
    passive_joints: bool = field(default=False, metadata={
        "unit": "-", "doc": "the body genome also chooses each joint's servo or spring (16 more "
                            "genes: a spring's presence and its frequency within "
                            "spring_frequency_bounds); false: a servo on every joint, and a "
                            "body genome of 50 genes"})
    spring_frequency_bounds: tuple[float, float] = field(default=(1.0, 6.0), metadata={
        "unit": "Hz", "valid": "0 < lo <= hi",
        "doc": "a body genome's bounds: a passive joint's spring frequency"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "head", _lengths("head", self.head, 3))
        segs = tuple(self.segments) if isinstance(self.segments, list | tuple) else ()
        if not MIN_SEGMENTS <= len(segs) <= MAX_SEGMENTS:
            raise ValueError(f"creature.segments must list {MIN_SEGMENTS} to {MAX_SEGMENTS} "
                             f"boxes behind the head, got {self.segments!r}")
        object.__setattr__(self, "segments", tuple(
            _lengths(f"segments[{i}]", s, 3) for i, s in enumerate(segs)))
        n = len(segs)
        bending = tuple(self.bending) if isinstance(self.bending, list | tuple) else ()
        if len(bending) != n or any(b not in BENDING for b in bending):
            raise ValueError(f"creature.bending must list {n} of {', '.join(map(repr, BENDING))} "
                             f"(one per joint, front first), got {self.bending!r}")
        object.__setattr__(self, "bending", bending)
        ranges = tuple(self.joint_range) if isinstance(self.joint_range, list | tuple) else ()
        if len(ranges) != n or not all(isinstance(v, int | float) and not isinstance(v, bool)
                                       and 0 < v <= 90 for v in ranges):
            raise ValueError(f"creature.joint_range must list {n} limits in (0, 90] degrees "
                             f"(one per joint), got {self.joint_range!r}")
        object.__setattr__(self, "joint_range", tuple(float(v) for v in ranges))
        springs = tuple(self.joint_spring) if isinstance(self.joint_spring, list | tuple) \
            else None
        if springs is None or len(springs) not in (0, n) or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                and v >= 0 for v in springs):
            raise ValueError(f"creature.joint_spring must list {n} numbers >= 0 (one per joint: "
                             f"0 for a servo, else the passive hinge's spring frequency in Hz), "
                             f"or be empty (a servo on every joint), got {self.joint_spring!r}")
        object.__setattr__(self, "joint_spring", tuple(float(v) for v in springs))
        for name in ("caudal_fin", "pectoral_fin"):
            v = tuple(getattr(self, name)) if isinstance(getattr(self, name), list | tuple) \
                else ()
            if len(v) != 2 or not all(isinstance(x, int | float) and not isinstance(x, bool)
                                      and math.isfinite(x) and x >= 0 for x in v) \
                    or (min(v) == 0) != (max(v) == 0):
                raise ValueError(f"creature.{name} must be two lengths > 0 (m), or [0, 0] for "
                                 f"none, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(x) for x in v))
        for name in ("fin_thickness", "eye_radius", "density", "motor_time_constant",
                     "motor_torque_per_area", "pectoral_range"):
            object.__setattr__(self, name, positive("creature", name, getattr(self, name)))
        if self.pectoral_range > 90:
            raise ValueError(f"creature.pectoral_range must be in (0, 90] degrees, got "
                             f"{self.pectoral_range!r}")
        object.__setattr__(self, "ballast", check_ballast(self.ballast))
        check_substeps(self.substeps)
        for name in ("padded_brain", "passive_joints"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"creature.{name} must be true or false, got "
                                 f"{getattr(self, name)!r}")
        self._check_bounds()
        if self.fin_share_max is not None:
            v = self.fin_share_max
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < 1:
                raise ValueError(f"creature.fin_share_max must be a number in (0, 1) (the fins' "
                                 f"largest share of the body's volume), got {v!r}")
            object.__setattr__(self, "fin_share_max", float(v))
        if self.volume is not None:
            target = positive("creature", "volume", self.volume)
            if abs(self.body_volume / target - 1) > 1e-12:  # (a saved, scaled body stays as is)
                self._scale((target / self.body_volume) ** (1 / 3))
            object.__setattr__(self, "volume", target)
        self._check_buildable()

    def _check_bounds(self) -> None:
        lo, hi = (tuple(self.segments_bounds) + (None, None))[:2]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (lo, hi)) or \
                len(self.segments_bounds) != 2 or not MIN_SEGMENTS <= lo <= hi <= MAX_SEGMENTS:
            raise ValueError(f"creature.segments_bounds must be two integers lo <= hi within "
                             f"[{MIN_SEGMENTS}, {MAX_SEGMENTS}], got {self.segments_bounds!r}")
        object.__setattr__(self, "segments_bounds", (lo, hi))

        def pair(name, value, top=math.inf):
            v = tuple(value) if isinstance(value, list | tuple) else ()
            if len(v) != 2 or not all(isinstance(x, int | float) and not isinstance(x, bool)
                                      and math.isfinite(x) for x in v) \
                    or not 0 < v[0] <= v[1] <= top:
                bound = "" if top == math.inf else f" <= {top:g}"
                raise ValueError(f"creature.{name} must be two numbers 0 < lo <= hi{bound}, got "
                                 f"{value!r}")
            return float(v[0]), float(v[1])

        for name in ("length_bounds", "height_bounds", "width_bounds"):
            object.__setattr__(self, name, pair(name, getattr(self, name)))
        object.__setattr__(self, "joint_range_bounds",
                           pair("joint_range_bounds", self.joint_range_bounds, 90))
        object.__setattr__(self, "spring_frequency_bounds",
                           pair("spring_frequency_bounds", self.spring_frequency_bounds))
        for name in ("caudal_fin_bounds", "pectoral_fin_bounds"):
            v = getattr(self, name)
            if not isinstance(v, list | tuple) or len(v) != 2:
                raise ValueError(f"creature.{name} must be two pairs [lo, hi] (m), got {v!r}")
            object.__setattr__(self, name, tuple(pair(name, x) for x in v))

    def _scale(self, s: float) -> None:
        for name in ("head", "caudal_fin", "pectoral_fin"):
            object.__setattr__(self, name, tuple(s * v for v in getattr(self, name)))
        object.__setattr__(self, "segments", tuple(tuple(s * v for v in seg)
                                                   for seg in self.segments))
        for name in ("fin_thickness", "eye_radius"):
            object.__setattr__(self, name, s * getattr(self, name))

    def _check_buildable(self) -> None:
        length, height, width = self.head
        ex, ey = self.eye_position
        if ex + self.eye_radius > length / 2 or ey + self.eye_radius > height / 2:
            raise ValueError(f"creature.eye_radius ({self.eye_radius:.4f} m) does not fit on the "
                             f"head ({length:.3f} x {height:.3f} m; the eyes sit 0.35 of its "
                             f"length ahead of its centre, a sixth of its height up): a larger "
                             f"head or smaller eyes")
        if self.has_pectoral:
            chord, _ = self.pectoral_fin
            fx, fy = self.pectoral_position
            if chord > length:
                raise ValueError(f"creature.pectoral_fin's chord ({chord:.3f} m) must fit on the "
                                 f"head's flank (its length {length:.3f} m)")
            gap = (ey - self.eye_radius) - (fy + self.fin_thickness / 2)
            if abs(ex - fx) < chord / 2 + self.eye_radius and gap < 0:
                raise ValueError("creature.pectoral_fin passes through the eyes: a thinner fin "
                                 "or a taller head")
        if not self.actuator_names:
            raise ValueError("creature: every joint is a spring (joint_spring) and there are no "
                             "pectoral fins: a body without a servo cannot swim; give a joint a "
                             "servo (joint_spring 0)")
        self._check_no_overlap()

    def parts_at_rest(self) -> list[tuple[str, str, tuple, tuple]]:
        """Every geom at rest as (name, body, centre, half sizes) in the head's frame (boxes;
        an eye: its centre and (r, r, r), a sphere)."""
        length, height, width = self.head
        parts = [("head", "seg0", (0.0, 0.0, 0.0), (length / 2, height / 2, width / 2))]
        ex, ey = self.eye_position
        r = self.eye_radius
        parts += [(f"eye_{side}", "seg0", (ex, ey, sign * width / 2), (r, r, r))
                  for side, sign in SIDES]
        x, prev = 0.0, length
        for i, (seg_len, h, w) in enumerate(self.segments, start=1):
            x -= (prev + seg_len) / 2
            parts.append((f"segments[{i - 1}]", f"seg{i}", (x, 0.0, 0.0),
                          (seg_len / 2, h / 2, w / 2)))
            prev = seg_len
        if self.has_caudal:
            fin_len, fin_h = self.caudal_fin
            parts.append(("caudal_fin", f"seg{len(self.segments)}",
                          (x - prev / 2 - fin_len / 2, 0.0, 0.0),
                          (fin_len / 2, fin_h / 2, self.fin_thickness / 2)))
        if self.has_pectoral:
            chord, span = self.pectoral_fin
            fx, fy = self.pectoral_position
            parts += [(f"pectoral_fin ({side})", f"fin_{side}",
                       (fx, fy, sign * (width + span) / 2),
                       (chord / 2, self.fin_thickness / 2, span / 2)) for side, sign in SIDES]
        return parts

    def _check_no_overlap(self, tol: float = 1e-9) -> None:
        """Refuses a body two of whose parts on different bodies overlap at rest (faces that
        touch, as at every joint, do not)."""
        parts = self.parts_at_rest()
        for a in range(len(parts)):
            for b in range(a + 1, len(parts)):
                (na, ba, ca, ha), (nb, bb, cb, hb) = parts[a], parts[b]
                if ba == bb:
                    continue
                gaps = [abs(p - q) - (u + v) for p, q, u, v in zip(ca, cb, ha, hb, strict=True)]
                sphere = [n for n in (na, nb) if n.startswith("eye")]
                if sphere:  # an eye against a box: the distance from its centre to the box
                    (c, r), (box_c, box_h) = ((ca, ha[0]), (cb, hb)) if na.startswith("eye") \
                        else ((cb, hb[0]), (ca, ha))
                    d = math.sqrt(sum(max(abs(p - q) - h, 0.0) ** 2
                                      for p, q, h in zip(c, box_c, box_h, strict=True)))
                    inside = d < r - tol
                else:
                    inside = all(g < -tol for g in gaps)
                if inside:
                    raise ValueError(f"creature: the {na} and the {nb} overlap at rest (a body "
                                     f"that intersects itself cannot be built)")

    # --- geometry -------------------------------------------------------------------------

    @property
    def eye_position(self) -> tuple[float, float]:
        """(forward, up) of the eyes from the head's centre, m (on its flanks)."""
        return 0.35 * self.head[0], self.head[1] / 6

    @property
    def pectoral_position(self) -> tuple[float, float]:
        """(forward, up) of the pectoral fins' roots from the head's centre, m."""
        chord = self.pectoral_fin[0]
        return min(0.25 * self.head[0], self.head[0] / 2 - chord / 2), -self.head[1] / 4

    @property
    def has_caudal(self) -> bool:
        return self.caudal_fin[0] > 0

    @property
    def has_pectoral(self) -> bool:
        return self.pectoral_fin[0] > 0

    @property
    def body_volume(self) -> float:
        """m^3: every box, fin plate and eye."""
        v = math.prod(self.head) + sum(math.prod(s) for s in self.segments)
        v += self._caudal_volume  # (0 without the fin: the same sum, to the bit)
        v += self._pectoral_volume
        return v + 2 * 4 / 3 * math.pi * self.eye_radius ** 3

    @property
    def fin_volume(self) -> float:
        """m^3: the fin plates'."""
        return self._caudal_volume + self._pectoral_volume

    @property
    def _caudal_volume(self) -> float:
        return self.caudal_fin[0] * self.caudal_fin[1] * self.fin_thickness

    @property
    def _pectoral_volume(self) -> float:
        return 2 * self.pectoral_fin[0] * self.pectoral_fin[1] * self.fin_thickness

    @property
    def length(self) -> float:
        return self.head[0] + sum(s[0] for s in self.segments) + \
            (self.caudal_fin[0] if self.has_caudal else 0.0)

    @property
    def n_segments(self) -> int:
        return 1 + len(self.segments)

    @property
    def body_names(self) -> list[str]:
        fins = [f"fin_{side}" for side, _ in SIDES] if self.has_pectoral else []
        return super().body_names + fins

    @property
    def passive(self) -> list[bool]:
        """Per joint, front first: whether it is a passive hinge on a spring (no servo)."""
        return [f > 0 for f in self.joint_spring] or [False] * len(self.segments)

    @property
    def actuator_names(self) -> list[str]:
        fins = [f"m_fin_{side}" for side, _ in SIDES] if self.has_pectoral else []
        return self.wave_actuators + fins

    @property
    def wave_actuators(self) -> list[str]:
        """The body's hinges' servos (the pectoral fins' pitch is no part of its wave; a
        passive hinge has none)."""
        return [f"m{i}" for i, p in enumerate(self.passive, start=1) if not p]

    @property
    def wave_joints(self) -> list[str] | None:
        """With a passive hinge, every body hinge (some without a servo); None otherwise."""
        return [f"j{i}" for i in range(1, len(self.segments) + 1)] if any(self.passive) \
            else None

    @property
    def brain_slots(self) -> tuple[list[int], int] | None:
        if not self.padded_brain:
            return None
        joints = [i for i, p in enumerate(self.passive) if not p]
        fins = [MAX_SEGMENTS, MAX_SEGMENTS + 1] if self.has_pectoral else []
        return joints + fins, MAX_SEGMENTS + 2

    @property
    def torques(self) -> list[float]:
        """N m: each servo's limit, the body's hinges front first (those with a servo), then
        the pectoral fins."""
        boxes = [self.head, *self.segments]
        out = [self.motor_torque_per_area * min(a[1] * a[2], b[1] * b[2])
               for a, b, p in zip(boxes[:-1], boxes[1:], self.passive, strict=True) if not p]
        if self.has_pectoral:
            out += [self.motor_torque_per_area * self.pectoral_fin[0] * self.fin_thickness] * 2
        return out

    # --- building ---------------------------------------------------------------------------

    def build(self, spec: mujoco.MjSpec, start) -> None:
        length, height, width = self.head
        colour = (0.5, 0.45, 0.65)
        head = spec.worldbody.add_body(name="seg0", pos=list(start))
        head.add_freejoint(name="root")
        add_box(head, "box0_dorsal", (length, height / 2, width), self.density * (1 - self.ballast),
                colour + (1,), pos=(0, height / 4, 0))
        add_box(head, "box0_ventral", (length, height / 2, width),
                self.density * (1 + self.ballast), colour + (1,), pos=(0, -height / 4, 0))
        ex, ey = self.eye_position
        add_eyes(head, [[ex, ey, side * width / 2] for _, side in SIDES], self.eye_radius,
                 self.density)
        parent, prev = head, length
        n = len(self.segments)
        for i, ((seg_len, h, w), bend, limit) in enumerate(
                zip(self.segments, self.bending, self.joint_range, strict=True), start=1):
            body = parent.add_body(name=f"seg{i}", pos=[-(prev + seg_len) / 2, 0, 0])
            add_hinge(body, f"j{i}", BENDING[bend], (seg_len / 2, 0, 0), limit,
                      spec.compiler.degree)
            shade = tuple(c * (1 - 0.5 * i / (n + 1)) for c in colour) + (1,)
            add_box(body, f"box{i}", (seg_len, h, w), self.density, shade)
            parent, prev = body, seg_len
        rear = -prev / 2
        if self.has_caudal:
            fin_len, fin_h = self.caudal_fin
            add_box(parent, "caudal_fin", (fin_len, fin_h, self.fin_thickness), self.density,
                    (0.35, 0.45, 0.6, 1), pos=(rear - fin_len / 2, 0, 0))
            rear -= fin_len
        parent.add_site(name="tip", pos=[rear, 0, 0], size=[0.01, 0, 0])
        joints = [f"j{i}" for i, p in enumerate(self.passive, start=1) if not p]
        if self.has_pectoral:
            chord, span = self.pectoral_fin
            fx, fy = self.pectoral_position
            for side, sign in SIDES:
                fin = head.add_body(name=f"fin_{side}", pos=[fx, fy, sign * (width + span) / 2])
                add_hinge(fin, f"j_fin_{side}", (0, 0, 1), (chord / 4, 0, 0),
                          self.pectoral_range, spec.compiler.degree)
                add_box(fin, f"fin_{side}", (chord, self.fin_thickness, span), self.density,
                        (0.35, 0.45, 0.6, 1))
                joints.append(f"j_fin_{side}")
        # one probe of the whole body (the fins' inertia counts) for the servos' gains and the
        # springs: k = I (2 pi f)^2, I the hinge's inertia at rest with the rest free
        springs = [(f"j{i}", f) for i, f in enumerate(self.joint_spring, start=1) if f > 0]
        inertias = effective_inertias(spec, joints + [j for j, _ in springs])
        for (joint, f), inertia in zip(springs, inertias[len(joints):], strict=True):
            spec.joint(joint).stiffness = [inertia * (2 * math.pi * f) ** 2, 0, 0]
        add_servos(spec, joints, self.actuator_names, time_constant=self.motor_time_constant,
                   torque=self.torques, inertias=inertias[:len(joints)])


def _unit(g: float) -> float:
    """A gene (any real number: the optimizers' Gaussian steps) to (0, 1), smoothly."""
    return 0.5 * (1.0 + math.tanh(g))


@dataclass(frozen=True)
class ChainGenome:
    """The body genes of a chain evolved with its brain: a fixed number of reals for every body
    the bounds allow (the optimizers need one dimension), decoded to a ChainDesign of the given
    ``volume`` with a padded brain (one genome length for every body).

    Genes, each squashed to (0, 1) by (1 + tanh g) / 2 and mapped to its bound: the number of
    segments; the head's length, height and width; per segment (8, the unused ones ignored) its
    three; per joint (8) its bending (lateral below one half, vertical above) and its range; the
    caudal fin's presence (above one half) and two sizes; the pectoral fins' presence and two
    sizes; with the template's ``passive_joints``, 16 more after them: per joint (8) a spring
    instead of its servo (above one half) and the spring's frequency. The eyes, the fin plates'
    thickness and the pectoral chord follow the head (the eyes' radius at most a quarter of its
    height and a tenth of its length, the plates at most a quarter of its height thick, the
    chord at most its length), so that every decoded body can be built; one that still cannot
    (with springs: a body with no servo at all) raises ValueError, which the evaluation scores
    worst and counts."""

    template: ChainDesign
    volume: float

    N_GENES: ClassVar[int] = 1 + 3 + 3 * MAX_SEGMENTS + 2 * MAX_SEGMENTS + 3 + 3
    SPRING_GENES: ClassVar[int] = 2 * MAX_SEGMENTS

    @property
    def size(self) -> int:
        return self.N_GENES + (self.SPRING_GENES if self.template.passive_joints else 0)

    def decode(self, genes) -> ChainDesign:
        genes = [float(g) for g in genes]
        if len(genes) != self.size or not all(math.isfinite(g) for g in genes):
            raise ValueError(f"a chain's body genes must be {self.size} finite numbers, got "
                             f"{len(genes)}")
        t = self.template
        it = iter(genes)

        def value(bounds):
            lo, hi = bounds
            return lo + _unit(next(it)) * (hi - lo)

        lo, hi = t.segments_bounds
        n = min(hi, lo + int(_unit(next(it)) * (hi - lo + 1)))
        head = (value(t.length_bounds), value(t.height_bounds), value(t.width_bounds))
        boxes = [(value(t.length_bounds), value(t.height_bounds), value(t.width_bounds))
                 for _ in range(MAX_SEGMENTS)]
        joints = [("vertical" if _unit(next(it)) > 0.5 else "lateral",
                   value(t.joint_range_bounds)) for _ in range(MAX_SEGMENTS)]
        caudal = _unit(next(it)) > 0.5
        caudal_fin = (value(t.caudal_fin_bounds[0]), value(t.caudal_fin_bounds[1]))
        pectoral = _unit(next(it)) > 0.5
        pectoral_fin = (value(t.pectoral_fin_bounds[0]), value(t.pectoral_fin_bounds[1]))
        springs = [(_unit(next(it)) > 0.5, value(t.spring_frequency_bounds))
                   for _ in range(MAX_SEGMENTS)] if t.passive_joints else []
        joint_spring = tuple(f if p else 0.0 for p, f in springs[:n])
        # parts that must fit on the head follow it: the eyes within it, the pectoral chord
        # along its flank, the fin plates thinner than a quarter of it
        eye = min(t.eye_radius, 0.25 * head[1], 0.1 * head[0])
        thickness = min(t.fin_thickness, 0.25 * head[1])
        pectoral_fin = (min(pectoral_fin[0], head[0]), pectoral_fin[1])

        def body(k=1.0):  # k: the fins' planform scale
            return replace(
                t, head=head, segments=tuple(boxes[:n]), eye_radius=eye,
                fin_thickness=thickness, bending=tuple(b for b, _ in joints[:n]),
                joint_range=tuple(r for _, r in joints[:n]), joint_spring=joint_spring,
                caudal_fin=tuple(k * v for v in caudal_fin) if caudal else (0.0, 0.0),
                pectoral_fin=tuple(k * v for v in pectoral_fin) if pectoral else (0.0, 0.0),
                volume=self.volume, padded_brain=True)

        out, top = body(), t.fin_share_max
        fins = out.fin_volume
        if top is not None and fins > top * out.body_volume:  # (shares: the same at any scale)
            rest = out.body_volume - fins
            out = body(math.sqrt(top * rest / ((1 - top) * fins)))
        return out

    def layout_key(self, body: ChainDesign) -> tuple:
        """What a batch of bodies must share (one compiled model's sizes): the segments, the
        fins. Bodies with the same key differ only in sizes, ranges and bendings."""
        return (len(body.segments), body.has_caudal, body.has_pectoral)
