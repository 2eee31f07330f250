"""The geoms the water acts on, as the plugin chooses them (for the NumPy twins)."""

from __future__ import annotations

import mujoco

from aquaevo.water.config import WaterConfig

_SUPPORTED = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_MESH): "mesh",
}


def water_geoms(model: mujoco.MjModel, config: WaterConfig):
    """(geom, "sphere" | "box" | "mesh") of every geom the water acts on: not the world's, not in
    an excluded group; another type is refused."""
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 or int(model.geom_group[g]) in config.exclude_groups:
            continue
        kind = _SUPPORTED.get(int(model.geom_type[g]))
        if kind is None:
            raise ValueError(f"geom {g} has a type the water does not model")
        yield g, kind
