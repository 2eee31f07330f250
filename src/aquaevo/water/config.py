"""Settings of the water: the config keys of the MuJoCo plugin ``aquaevo.water``.

The plugin's name and these keys are a public contract (other tools write them into MJCF files).
Defaults are the paper's (Nakamura et al. 2009, section 2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

PLUGIN_NAME = "aquaevo.water"
DRAG_READINGS = ("pressure", "projected")


@dataclass(frozen=True)
class WaterConfig:
    """The water's physical constants and the reading of the drag law.

    Gravity is the model's ``opt.gravity`` and the water's own velocity is ``opt.wind``; neither
    is a key here.
    """

    density: float = field(default=998.203, metadata={
        "unit": "kg/m^3", "valid": ">= 0", "doc": "rho of eqs. (1) and (2)"})
    cd_sphere: float = field(default=0.47, metadata={
        "unit": "-", "valid": ">= 0", "doc": "drag coefficient of sphere geoms"})
    cd_box: float = field(default=1.50, metadata={
        "unit": "-", "valid": ">= 0", "doc": "drag coefficient of box geoms"})
    cd_mesh: float = field(default=2.10, metadata={
        "unit": "-", "valid": ">= 0", "doc": "drag coefficient of mesh geoms"})
    drag: str = field(default="pressure", metadata={
        "unit": "-", "valid": '"pressure" or "projected"',
        "doc": "the drag law's direction: along the face normal (pressure) or along -u "
               "(projected)"})
    exclude_groups: tuple[int, ...] = field(default=(), metadata={
        "unit": "-", "valid": "geom groups, integers 0-30",
        "doc": "geom groups that feel no water at all"})
    skin_friction: float = field(default=0.0, metadata={
        "unit": "-", "valid": ">= 0",
        "doc": "C_f of the skin friction, a tangential stress 1/2 rho C_f |u_t| u_t on every "
               "face element of boxes and meshes (0: none, the paper's water)"})
    occlusion: bool = field(default=False, metadata={
        "unit": "-", "doc": "the parts of faces covered by another box of the same creature at "
                            "rest feel no water (false: every face meets the water, the paper's)"})
    added_mass: bool = field(default=False, metadata={
        "unit": "-", "doc": "every body carries the water's added mass and inertia of its geoms, "
                            "with the Kirchhoff forces (false: none, the paper's); needs the "
                            "Newton or CG solver"})
    shedding: bool = field(default=False, metadata={
        "unit": "-", "doc": "every box's trailing edges shed the water's lateral momentum into "
                            "the wake: Lighthill's reactive thrust, a slender fin's lift (false: "
                            "none, the paper's)"})

    def __post_init__(self) -> None:
        for name in ("density", "cd_sphere", "cd_box", "cd_mesh", "skin_friction"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"water.{name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"water.{name} must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("occlusion", "added_mass", "shedding"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"water.{name} must be true or false, got "
                                 f"{getattr(self, name)!r}")
        if self.drag not in DRAG_READINGS:
            valid = ", ".join(map(repr, DRAG_READINGS))
            raise ValueError(f"water.drag must be one of {valid}, got {self.drag!r}")
        groups = self.exclude_groups
        if isinstance(groups, str | bytes) or not hasattr(groups, "__iter__"):
            raise ValueError(f"water.exclude_groups must be a list of integers, got {groups!r}")
        groups = tuple(groups)
        for g in groups:
            if isinstance(g, bool) or not isinstance(g, int) or not 0 <= g <= 30:
                raise ValueError(
                    f"water.exclude_groups must hold geom groups, integers 0-30, got {g!r}"
                )
        object.__setattr__(self, "exclude_groups", groups)

    def plugin_config(self) -> dict[str, str]:
        """The plugin's config attributes (key -> value string), exact to the last bit."""
        return {
            "density": repr(self.density),
            "cd_sphere": repr(self.cd_sphere),
            "cd_box": repr(self.cd_box),
            "cd_mesh": repr(self.cd_mesh),
            "drag": self.drag,
            "exclude_groups": " ".join(str(g) for g in self.exclude_groups),
            # (the paper's water leaves these keys out: its models stay as they were)
            "skin_friction": repr(self.skin_friction) if self.skin_friction else "",
            "occlusion": "true" if self.occlusion else "",
            "added_mass": "true" if self.added_mass else "",
            "shedding": "true" if self.shedding else "",
        }

    def drag_coefficient(self, geom_type: str) -> float:
        """C_D for a geom type name: 'sphere', 'box' or 'mesh'."""
        return {"sphere": self.cd_sphere, "box": self.cd_box, "mesh": self.cd_mesh}[geom_type]

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], *, where: str = "water") -> WaterConfig:
        """Build from a mapping (e.g. a TOML table); an unknown key is refused by name."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(
                f"unknown key {where}.{unknown[0]}; valid keys are: {', '.join(sorted(known))}"
            )
        return cls(**dict(values))

    def to_mapping(self) -> dict[str, Any]:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in fields(self)}


# the physical water of examples/water.toml (docs/explanation/water.md): the paper's, with
# occlusion, skin friction (C_f = 0.01), added mass and shedding
PHYSICAL = {"occlusion": True, "skin_friction": 0.01, "added_mass": True, "shedding": True}
