"""Recording one episode: the state at every control step, for analysis, replay and reports.

The episode is the evaluation's own (the same model, genome and steps: its fitness is
bit-identical to ``Evaluator.evaluate``'s); the extra ``mj_forward`` calls that read the state leave
it unchanged.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import mujoco
import numpy as np
from tqdm import tqdm

from aquaevo.brain.reference import state_slices
from aquaevo.creature.base import rest_geometry
from aquaevo.evaluate.local import check_genomes, light_mocap, warned
from aquaevo.task.world import EpisodeSettings, World, build_world
from aquaevo.water import plugin_wrenches


@dataclass(frozen=True)
class Recording:
    """One episode at every control step t = 0..steps (arrays have steps + 1 rows)."""

    time: np.ndarray  # (T,) s
    body_pos: np.ndarray  # (T, nbody, 3) m, world frame, the creature's bodies head to tail
    body_quat: np.ndarray  # (T, nbody, 4) orientation (w, x, y, z)
    sensor_pos: np.ndarray  # (T, nsensor, 3) m
    joint_angle: np.ndarray  # (T, nact) rad
    joint_speed: np.ndarray  # (T, nact) rad/s
    target: np.ndarray  # (T, nact) rad/s, the oscillators' targets set at that control step
    R: np.ndarray  # (T, nact) rad/s, oscillator amplitudes (network outputs)
    Omega: np.ndarray  # (T, nact) rad/s, oscillator frequencies (network outputs)
    command: np.ndarray  # (T, nact) rad/s, what the servos receive then (target after the guard)
    fitness: float  # eq. (4), +inf if diverged
    diverged: bool
    body_names: tuple[str, ...]
    com: np.ndarray  # (T, 3) m, the creature's centre of mass
    tip: np.ndarray  # (T, 3) m, its tail tip (the ``tip`` site, else its rear-most point)
    positive_work: np.ndarray  # (T,) J, sum over physics steps so far of max(0, servo power) dt
    mass: float  # kg, the creature's
    water_force: np.ndarray | None = None  # (T, nbody, 3) N, the water's force on each body
    water_torque: np.ndarray | None = None  # (T, nbody, 3) N m, its torque about each body's
    # centre of mass (both world frame; the added mass's forces apart)
    outputs: np.ndarray | None = None  # (T, 2 nact): the network's raw outputs at each control
    # step, before the mapping to (R, Omega), interleaved (R, Omega) actuator by actuator
    inputs: np.ndarray | None = None  # (T, n_in): the network's inputs at each control step (as
    # scaled by brain.normalize), in docs/explanation/brains.md's order
    wave_angle: np.ndarray | None = None  # (T, k) rad: the creature's ``wave_joints`` (where it
    # names them: hinges some of which have no servo), else None (joint_angle holds the wave)

    def light_distance(self, light) -> np.ndarray:
        """(T,) m: the mean distance of the sensors to ``light``, at every control step (what
        ``aquaevo analyze`` calls the distance to the light)."""
        return np.linalg.norm(self.sensor_pos - np.asarray(light, dtype=float), axis=2).mean(axis=1)


def record(genome: np.ndarray, settings: EpisodeSettings | None = None, *,
           world: World | None = None, water_forces: bool = False, light=None,
           progress: bool = False) -> Recording:
    """Re-simulate one genome with the same model and steps as evaluation, reading the state at
    every control step (extra mj_forward calls leave the episode unchanged: the brain commits its
    state only when a step is taken). ``water_forces`` adds each body's water force and torque,
    the plugin's own (``aquaevo.water.plugin_wrenches`` at that mj_forward's state: what it
    applies there). ``progress`` shows a bar over the control steps on stderr."""
    world = world or build_world(settings)
    s = world.settings
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = check_genomes(np.asarray(genome)[None], world.layout.size)[0]
    if light is not None:  # this episode's light (the world's task.light otherwise)
        data.mocap_pos[light_mocap(model)] = np.asarray(light, dtype=np.float64)
    names = tuple(s.creature.body_names)
    bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
    n = s.creature.n_actuators
    joints = [model.actuator_trnid[i, 0] for i in range(n)]
    qadr = [model.jnt_qposadr[j] for j in joints]
    dadr = [model.jnt_dofadr[j] for j in joints]
    wave_qadr = None if s.creature.wave_joints is None else [
        model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
        for j in s.creature.wave_joints]
    sl = state_slices(n, world.layout.n_out)
    T = s.task.steps + 1
    out = {k: [] for k in ("time", "body_pos", "body_quat", "sensor_pos", "joint_angle",
                           "joint_speed", "target", "R", "Omega", "command", "com", "tip",
                           "positive_work", "outputs", "inputs", "wave_angle")}
    wrenches = []
    root = bodies[0]
    if s.creature.tip_site is not None:
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s.creature.tip_site)

        def tip():
            return data.site_xpos[site].copy()
    else:
        rest = rest_geometry(model, root)

        def tip():
            b = rest["rear_body"]
            return data.xpos[b] + data.xmat[b].reshape(3, 3) @ rest["rear_point"]
    work = 0.0
    for t in tqdm(range(T), desc="recording", unit="step", file=sys.stderr, disable=not progress):
        mujoco.mj_forward(model, data)
        out["com"].append(data.subtree_com[root].copy())
        out["tip"].append(tip())
        out["positive_work"].append(work)
        st = data.plugin_state[world.brain_state]
        out["time"].append(data.time)
        out["body_pos"].append(data.xpos[bodies].copy())
        out["body_quat"].append(data.xquat[bodies].copy())
        out["sensor_pos"].append(data.site_xpos[list(world.sensor_sites)].copy())
        out["joint_angle"].append(data.qpos[qadr].copy())
        if wave_qadr is not None:
            out["wave_angle"].append(data.qpos[wave_qadr].copy())
        out["joint_speed"].append(data.qvel[dadr].copy())
        out["target"].append(st[sl["target"]].copy())
        out["R"].append(st[sl["R"]].copy())
        out["Omega"].append(st[sl["Omega"]].copy())
        out["outputs"].append(st[sl["out"]].copy())
        out["inputs"].append(st[sl["inputs"]].copy())
        out["command"].append(data.ctrl[:n].copy())
        if water_forces:
            wrenches.append(plugin_wrenches(model, data)[bodies])
        if t < T - 1:
            for k in range(s.physics.substeps):
                if k:
                    mujoco.mj_forward(model, data)  # the power at this physics step's start
                power = data.actuator_force[:n] * data.actuator_velocity[:n]
                work += float(np.maximum(power, 0.0).sum()) * model.opt.timestep
                mujoco.mj_step(model, data)
    st = data.plugin_state[world.brain_state]
    diverged = bool(st[sl["diverged"]]) or warned(data)
    out["wave_angle"] = out["wave_angle"] if wave_qadr is not None else None
    wrench = np.array(wrenches) if water_forces else None
    return Recording(**{k: None if v is None else np.array(v) for k, v in out.items()},
                     fitness=float("inf") if diverged else float(st[sl["fitness"]]),
                     diverged=diverged, body_names=names, mass=float(model.body_subtreemass[root]),
                     water_force=None if wrench is None else wrench[..., :3],
                     water_torque=None if wrench is None else wrench[..., 3:])
