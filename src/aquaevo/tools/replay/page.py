"""``replay.html``: one self-contained page (three.js inlined; no network request at all) that
replays a recorded episode: the bottom, the light, the creature's bodies at their real shapes and
sizes, the head's trail, play / pause / scrub / speed, an orbit camera, and optional arrows for the
water's force on each body. It starts playing when opened and works from ``file://``."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from aquaevo.evaluate import Recording
from aquaevo.experiment.rundir import atomic_write_text
from aquaevo.task.world import World

_GEOM_TYPES = {int(mujoco.mjtGeom.mjGEOM_BOX): "box", int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
               int(mujoco.mjtGeom.mjGEOM_MESH): "mesh"}


def _round(a: np.ndarray, digits: int = 5) -> list:
    return np.round(np.asarray(a, dtype=float), digits).tolist()


def replay_data(recording: Recording, world: World, *, title: str = "") -> dict:
    """The page's data: geoms in each body's frame, and per control step the bodies' poses."""
    model = world.model
    bodies = []
    for name in recording.body_names:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        geoms = []
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]):
            kind = _GEOM_TYPES.get(int(model.geom_type[g]))
            if kind is None:
                continue
            geom = {"type": kind, "size": _round(model.geom_size[g]),
                    "pos": _round(model.geom_pos[g]), "quat": _round(model.geom_quat[g]),
                    "rgba": _round(model.geom_rgba[g], 3)}
            if kind == "mesh":  # vertices in the geom's frame, triangles as vertex indices
                m = model.geom_dataid[g]
                va, vn = model.mesh_vertadr[m], model.mesh_vertnum[m]
                fa, fn = model.mesh_faceadr[m], model.mesh_facenum[m]
                geom["vertices"] = _round(model.mesh_vert[va:va + vn].ravel())
                geom["faces"] = model.mesh_face[fa:fa + fn].ravel().astype(int).tolist()
            geoms.append(geom)
        bodies.append({"name": name, "geoms": geoms})
    light = np.array(world.settings.task.light)
    dist = recording.light_distance(light)
    frames = {"time": _round(recording.time, 4), "pos": _round(recording.body_pos),
              "quat": _round(recording.body_quat), "dist": _round(dist, 4)}
    force_scale = 0.0
    if recording.water_force is not None:
        frames["force"] = _round(recording.water_force, 4)
        peak = float(np.percentile(np.linalg.norm(recording.water_force, axis=2), 95))
        force_scale = 0.6 / peak if peak > 0 else 0.0
    fitness = "inf (diverged)" if not np.isfinite(recording.fitness) else f"{recording.fitness:.2f}"
    return {"title": title or "aquaevo", "light": light.tolist(), "bodies": bodies,
            "frames": frames, "control_dt": world.settings.physics.control_dt,
            "fitness": fitness, "force_scale": force_scale}


def write_replay_html(path: str | Path, data: dict) -> Path:
    """Write the page: the vendored three.js bundle and the data inlined into one HTML file,
    written atomically."""
    pkg = resources.files("aquaevo.tools.replay")
    template = (pkg / "template.html").read_text()
    three = (pkg / "vendor" / "three.bundle.min.js").read_text()
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = data["title"].replace("&", "&amp;").replace("<", "&lt;")
    html = (template.replace("__TITLE__", title).replace("__DATA__", payload)
            .replace("__THREE__", three.replace("</script", "<\\/script")))
    return atomic_write_text(Path(path), html)
