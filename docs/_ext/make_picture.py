"""Render docs/_static/swimmer.gif, the picture at the top of the README and the docs' index: a
committed evolved run's elite swimming to its light, drawn by the project's own renderer
(``aquaevo.tools.replay.render_frames``, MuJoCo's, headless EGL without a display).

``make picture`` runs it; ``python docs/_ext/make_picture.py [RUN_DIR] [OUT.gif]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image

import aquaevo  # (before MuJoCo: it sets MUJOCO_GL=egl without a display)
from aquaevo.task.world import build_world
from aquaevo.tools.replay import render_frames

ROOT = Path(__file__).resolve().parents[2]
RUN = ROOT / "studies" / "coevolution" / "coevolution-seed2"  # a body evolved with its brain
OUT = ROOT / "docs" / "_static" / "swimmer.gif"
FPS = 12  # frames per simulated second
SIZE = (400, 300)  # width, height in pixels
COLOURS = 64  # one palette for every frame: a small file, no flicker


def frames(run_dir: Path) -> list[np.ndarray]:
    """(height, width, 3) uint8 frames of the elite's episode, FPS a simulated second."""
    run = aquaevo.load_run(run_dir)
    genome, _ = run.genome()
    episode, body_genome = run.settings.episode.body_of(genome)  # (the evolved body's own)
    world = build_world(episode)
    every = max(1, round(1 / (episode.physics.control_dt * FPS)))
    return [frame for _, frame in render_frames(world, body_genome, every=every,
                                                width=SIZE[0], height=SIZE[1])]


def write_gif(path: Path, images: list[np.ndarray]) -> None:
    """An endlessly looping GIF of ``images`` at FPS, in one adaptive palette."""
    sample = Image.fromarray(np.concatenate(images[:: max(1, len(images) // 8)], axis=0))
    palette = sample.quantize(colors=COLOURS, method=Image.Quantize.MEDIANCUT)
    pictures = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE)
                for f in images]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    pictures[0].save(tmp, format="GIF", save_all=True, append_images=pictures[1:],
                     duration=round(1000 / FPS), loop=0, optimize=True)
    tmp.replace(path)


def main(argv: list[str]) -> None:
    run_dir = Path(argv[0]) if argv else RUN
    out = Path(argv[1]) if len(argv) > 1 else OUT
    images = frames(run_dir)
    write_gif(out, images)
    print(f"{out}: {len(images)} frames, {out.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main(sys.argv[1:])
