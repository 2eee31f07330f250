import os

# headless rendering: MuJoCo picks its OpenGL backend when first imported
os.environ.setdefault("MUJOCO_GL", "egl" if not os.environ.get("DISPLAY") else "glfw")

import aquaevo  # noqa: E402, F401, I001  (registers the plugins for every test)
import mujoco
import numpy as np
import pytest


BOX = mujoco.mjtGeom.mjGEOM_BOX
SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE
MESH = mujoco.mjtGeom.mjGEOM_MESH


def random_water_spec(rng: np.random.Generator, *, nbody: int = 3, meshes: bool = True):
    """A spec of free bodies with random boxes, spheres and convex meshes at random poses."""
    spec = mujoco.MjSpec()
    spec.option.gravity = rng.normal(size=3) * 5
    spec.option.wind = rng.normal(size=3)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.1, 0.2, 0], pos=[0, 0, 3])
    if meshes:
        for i in range(2):
            spec.add_mesh(name=f"hull{i}", uservert=(rng.normal(size=(12, 3)) * [0.3, 0.2, 0.1])
                          .ravel().tolist())
    parents = []
    for k in range(nbody):
        if k and rng.random() < 0.5:  # a child in a chain: hinge, slide, ball or welded
            parent = parents[rng.integers(len(parents))]
            body = parent.add_body(pos=rng.normal(size=3) * 0.4, quat=rng.normal(size=4))
            kind = rng.integers(4)
            if kind == 0:
                body.add_joint(type=mujoco.mjtJoint.mjJNT_HINGE, axis=rng.normal(size=3))
            elif kind == 1:
                body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=rng.normal(size=3))
            elif kind == 2:
                body.add_joint(type=mujoco.mjtJoint.mjJNT_BALL)
        else:
            body = spec.worldbody.add_body(pos=rng.normal(size=3), quat=rng.normal(size=4))
            body.add_freejoint()
        parents.append(body)
        for _ in range(rng.integers(1, 4)):
            kind = rng.choice([BOX, SPHERE, MESH] if meshes else [BOX, SPHERE])
            geom = body.add_geom(type=kind, pos=rng.normal(size=3) * 0.3, quat=rng.normal(size=4),
                                 density=rng.uniform(500, 1500))
            if kind == BOX:
                geom.size = rng.uniform(0.01, 0.5, 3)
            elif kind == SPHERE:
                geom.size = [rng.uniform(0.02, 0.3), 0, 0]
            else:
                geom.meshname = f"hull{rng.integers(2)}"
    return spec


def small_run_config(steps: int = 120, generations: int = 2) -> str:
    """A TOML config for a run small enough for a test: population 8 (2 elite, 2 parents,
    2 random), short episodes."""
    return (f"[ga]\npopulation = 8\nelite = 2\nparents = 2\nrandom = 2\n"
            f"[task]\nsteps = {steps}\n[run]\ngenerations = {generations}\n")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


# a small run of the paper's GA (population 8), for tests of runs: steps and generations to fill
SMALL_RUN = """
[ga]
population = 8
elite = 2
parents = 2
random = 2
[task]
steps = {steps}
[run]
generations = {generations}
"""


def history_columns(run_dir) -> np.ndarray:
    """A run's history.csv without elapsed_s (the columns a rerun or resume must reproduce)."""
    from pathlib import Path

    from aquaevo.experiment.rundir import read_history

    return np.delete(read_history(Path(run_dir)), 5, axis=1)
