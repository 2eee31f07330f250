"""``elite.mp4``: an episode rendered by MuJoCo's Renderer (headless EGL without a display:
``import aquaevo`` sets MUJOCO_GL=egl then, before MuJoCo is imported), written with
imageio-ffmpeg. The ``follow`` camera keeps the creature in view, upright in the y-up world, with
the light visible."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from aquaevo.task.world import World


def render_frames(world: World, genome: np.ndarray, *, camera: str = "follow",
                  every: int = 2, width: int = 640, height: int = 480,
                  steps: list[int] | None = None) -> Iterator[tuple[int, np.ndarray]]:
    """(control step, RGB frame (height, width, 3) uint8) at every ``every``-th control step (or
    at the given ``steps``), re-simulating the episode with the evaluation's model."""
    from mujoco.rendering.classic import gl_context

    if gl_context.GLContext.__module__ == "mujoco.glfw" and not os.environ.get("DISPLAY"):
        raise RuntimeError("MuJoCo was imported before aquaevo without MUJOCO_GL set, and there "
                           "is no display: set MUJOCO_GL=egl (or import aquaevo first)")
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = genome
    wanted = set(range(0, world.settings.task.steps + 1, every) if steps is None else steps)
    substeps = world.settings.physics.substeps
    with mujoco.Renderer(model, height, width) as renderer:
        for t in range(world.settings.task.steps + 1):
            if t in wanted:
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=camera)
                yield t, renderer.render().copy()
            if t < world.settings.task.steps:
                mujoco.mj_step(model, data, nstep=substeps)


def write_video(path: str | Path, world: World, genome: np.ndarray, *, fps: int = 30,
                width: int = 640, height: int = 480) -> int:
    """Write an H.264 MP4 of the episode (one frame every 1/fps s of simulated time), atomically;
    returns the number of frames."""
    import imageio.v2 as imageio

    control_hz = round(1 / world.settings.physics.control_dt)
    every = max(1, round(control_hz / fps))
    count = 0
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")  # renamed onto path when complete
    try:
        with imageio.get_writer(str(tmp), fps=control_hz / every, codec="libx264", quality=7,
                                macro_block_size=16, ffmpeg_log_level="error") as writer:
            for _, frame in render_frames(world, genome, every=every, width=width,
                                          height=height):
                writer.append_data(frame)
                count += 1
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return count
