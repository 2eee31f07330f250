"""studies/swimmers/swimmers.png: each body plan's seed-0 elite, seen from above and from the side,
at four moments of its episode (the camera follows its centre of mass; the light is the yellow
sphere). Usage: python studies/swimmers/swimmers_figure.py runs/swimmers [--out
studies/swimmers/...] [--kinds flatfish,eel,fish] (studies/swimmers/ray.png: ``runs/swimmers-
paper --kinds ray``)"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
import matplotlib  # noqa: E402

import aquaevo  # noqa: E402, F401  (registers the plugins)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402

from aquaevo.experiment.rundir import load_elite, saved_settings  # noqa: E402
from aquaevo.task.world import build_world  # noqa: E402

STEPS = (120, 240, 360, 480)  # control steps shown (2, 4, 6, 8 s)


def frames(run: Path, azimuth: float, elevation: float) -> list:
    """MuJoCo's free camera takes z as up; in this y-up world (azimuth -90, elevation 0) looks
    down along -y, and (90, -89) looks along -z from the creature's right side."""
    settings = saved_settings(run).episode
    genome, _ = load_elite(run, settings.layout.size)
    world = build_world(settings)
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = genome
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, settings.creature.root)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 2.2, azimuth, elevation
    out = []
    with mujoco.Renderer(model, 240, 320) as renderer:
        for t in range(max(STEPS) + 1):
            if t in STEPS:
                mujoco.mj_forward(model, data)
                cam.lookat[:] = data.subtree_com[root]
                renderer.update_scene(data, camera=cam)
                out.append(renderer.render().copy())
            mujoco.mj_step(model, data, nstep=settings.physics.substeps)
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", type=Path)
    parser.add_argument("--out", type=Path, default=Path("studies/swimmers/swimmers.png"))
    parser.add_argument("--kinds", default="flatfish,eel,fish",
                        help="comma-separated body plans, one pair of rows each")
    args = parser.parse_args()
    kinds = tuple(k for k in args.kinds.split(",") if k)
    fig, axes = plt.subplots(2 * len(kinds), len(STEPS), figsize=(2.6 * len(STEPS),
                                                                  2.0 * 2 * len(kinds)), dpi=90)
    for k, kind in enumerate(kinds):
        run = args.study / f"{kind}-seed0"
        for v, (label, view) in enumerate((("above", (-90.0, 0.0)), ("side", (90.0, -89.0)))):
            for j, image in enumerate(frames(run, *view) if run.exists() else []):
                ax = axes[2 * k + v, j]
                ax.imshow(image)
                ax.set_xticks([])
                ax.set_yticks([])
                if j == 0:
                    ax.set_ylabel(f"{kind}\n{label}", fontsize=9)
                if k == 0 and v == 0:
                    ax.set_title(f"{STEPS[j] / 60:.0f} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(args.out)


if __name__ == "__main__":
    main()
