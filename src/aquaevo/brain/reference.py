"""NumPy twin of the ``aquaevo.brain`` plugin's control step (inputs, network, oscillator)."""

from __future__ import annotations

import mujoco
import numpy as np

from aquaevo.brain.config import BrainConfig, GenomeLayout

# plugin_state layout, see plugin.c
S_STEP, S_TIME0, S_FIT, S_DIV, S_FIT_P, S_DIV_P, S_TICKS, S_PHASE = range(8)


def state_slices(n_act: int, n_out: int | None = None) -> dict[str, slice | int]:
    """Named parts of the brain's plugin_state for ``n_act`` actuators (and a network of
    ``n_out`` outputs: 2 n_act unless it has more servo slots than servos)."""
    p = S_PHASE
    n_out = 2 * n_act if n_out is None else n_out
    return {
        "step": S_STEP, "fitness": S_FIT_P, "diverged": S_DIV_P, "ticks": S_TICKS,
        "phase": slice(p, p + n_act), "phase_next": slice(p + n_act, p + 2 * n_act),
        "R": slice(p + 2 * n_act, p + 3 * n_act), "Omega": slice(p + 3 * n_act, p + 4 * n_act),
        "target": slice(p + 4 * n_act, p + 5 * n_act),
        "dist": p + 5 * n_act,  # the control step's term of eq. (4)
        "out": slice(p + 5 * n_act + 1, p + 5 * n_act + 1 + n_out),  # the network's raw outputs
        "inputs": slice(p + 5 * n_act + 1 + n_out, None),  # its inputs (the rest of the state)
    }


def _rotation_vector(quat: np.ndarray) -> np.ndarray:
    quat = quat if quat[0] >= 0 else -quat
    s = np.linalg.norm(quat[1:])
    if s == 0:
        return np.zeros(3)
    angle = 2 * np.arctan2(s, quat[0])
    return quat[1:] / s * angle


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, v1, w2, v2 = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def _conj(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def network_inputs_reference(
    model: mujoco.MjModel, data: mujoco.MjData, phi: np.ndarray, sensors: list[int],
    light: np.ndarray, config: BrainConfig | None = None,
    slots: tuple[list[int], int] | None = None,
) -> np.ndarray:
    """The network's inputs (table 1) at the current state, (7 n_act + 4 n_sensor,); with
    ``config.normalize`` angles over the joint's limit, angular velocities over r_max, phases
    wrapped to [-pi, pi) over pi. With ``slots`` (each servo's slot, the number of slots) the
    servos' inputs sit in their slots, (7 n_slots + 4 n_sensor,), the empty slots' 0, and
    ``phi`` has one phase per slot."""
    config = config or BrainConfig()
    if slots is not None:
        where, n_slots = slots
        own = network_inputs_reference(model, data, np.asarray(phi)[list(where)], sensors,
                                       light, config)
        n = model.nu
        x = np.zeros(7 * n_slots + 4 * len(sensors))
        for i, s in enumerate(where):
            x[6 * s:6 * s + 6] = own[6 * i:6 * i + 6]
            x[6 * n_slots + s] = own[6 * n + i]
        x[7 * n_slots:] = own[7 * n:]
        return x
    x = []
    for i in range(model.nu):
        joint = model.actuator_trnid[i, 0]
        child = model.jnt_bodyid[joint]
        parent = model.body_parentid[child]
        rel = _quat_mul(_conj(data.xquat[parent]), data.xquat[child])
        rest = _quat_mul(_conj(model.body_quat[child]), rel)
        limit = np.max(np.abs(model.jnt_range[joint])) if model.jnt_limited[joint] else 0.0
        sa = 1 / (limit if limit > 0 else np.pi) if config.normalize else 1.0
        sw = 1 / config.r_max if config.normalize else 1.0
        x.extend(_rotation_vector(rest) * sa)
        w = np.zeros((2, 6))
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, child, w[0], 0)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, parent, w[1], 0)
        x.extend(data.xmat[child].reshape(3, 3).T @ (w[0, :3] - w[1, :3]) * sw)
    phi = np.asarray(phi, dtype=float)
    x.extend((phi - 2 * np.pi * np.floor(phi / (2 * np.pi) + 0.5)) / np.pi
             if config.normalize else phi)
    for site in sensors:
        body = model.site_bodyid[site]
        local = data.xmat[body].reshape(3, 3).T @ (light - data.site_xpos[site])
        alpha, beta = np.arctan2(local[2], local[0]), np.arctan2(local[1], local[0])
        x.extend([np.sin(alpha), np.cos(alpha), np.sin(beta), np.cos(beta)])
    return np.array(x)


def cpg_inputs_reference(model: mujoco.MjModel, data: mujoco.MjData, sensors: list[int],
                        light: np.ndarray) -> np.ndarray:
    """The steering CPG's inputs (u, v): the light's bearing over pi and its elevation over
    pi / 2, seen from the eyes' mean in the frame of the first eye's body."""
    eye = np.mean([data.site_xpos[s] for s in sensors], axis=0)
    body = model.site_bodyid[sensors[0]]
    d = data.xmat[body].reshape(3, 3).T @ (np.asarray(light) - eye)
    return np.array([np.arctan2(d[2], d[0]) / np.pi,
                     np.arctan2(d[1], np.hypot(d[0], d[2])) / (np.pi / 2)])


def servo_commands_reference(model: mujoco.MjModel, data: mujoco.MjData, target: np.ndarray,
                             config: BrainConfig, position=(), feedforward=None) -> np.ndarray:
    """The servos' commands (nu,) rad/s at the current physics step: the control step's targets
    (a position servo's, among ``position``: (its angle - the joint's) / position_time; with the
    CPG's ``feedforward`` speeds (nu,) every servo is one, that speed added), each limited towards
    its joint's limit to (distance to the limit) / ``config.limit_brake``."""
    command = np.array(target, dtype=float)
    if feedforward is not None:
        position = range(model.nu)
    for i in position:
        q = data.qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]]
        command[i] = (target[i] - q) / config.position_time
        if feedforward is not None:
            command[i] += feedforward[i]
    if config.limit_brake <= 0:
        return command
    for i in range(model.nu):
        joint = model.actuator_trnid[i, 0]
        if not model.jnt_limited[joint]:
            continue
        q = data.qpos[model.jnt_qposadr[joint]]
        if not np.isfinite(q):
            continue
        lo, hi = model.jnt_range[joint]
        command[i] = min(command[i], (hi - q) / config.limit_brake)
        command[i] = max(command[i], (lo - q) / config.limit_brake)
    return command


def control_step_reference(
    model: mujoco.MjModel, data: mujoco.MjData, genome: np.ndarray, config: BrainConfig,
    layout: GenomeLayout, phase: np.ndarray, sensors: list[int], light: np.ndarray,
    control_dt: float, slots: tuple[list[int], int] | None = None, position=(),
) -> dict[str, np.ndarray]:
    """One control step from the current state and oscillator ``phase`` (n_act,): the network's
    outputs, R, Omega (rad/s), the target joint speeds (rad/s) and the next phase (with
    ``slots``, each servo's from its slot; the CPG's: its outputs (tanh z, feed-forward speed)
    per slot)."""
    if layout.kind == "cpg":
        return _cpg_step_reference(model, data, genome, config, layout, phase, sensors, light,
                                   control_dt, slots)
    p = layout.unpack(genome)
    x = network_inputs_reference(model, data, p["phi"], sensors, light, config, slots)
    hidden = np.tanh(x @ p["W1"] + p["b1"])
    out = np.tanh(hidden @ p["W2"] + p["b2"])
    where = np.arange(model.nu) if slots is None else np.asarray(slots[0])
    R = config.r_max * 0.5 * (out[2 * where] + 1)
    Omega = config.omega_max * 0.5 * (out[2 * where + 1] + 1)
    phi = p["phi"][where]
    target = R * np.sin(phase + phi)
    phase_next = phase + Omega * control_dt
    for i in position:  # a position servo: its angle, out x the joint's limit
        joint = model.actuator_trnid[i, 0]
        target[i] = out[2 * where[i]] * np.max(np.abs(model.jnt_range[joint]))
        R[i] = Omega[i] = 0.0
        phase_next[i] = phase[i]
    return {
        "inputs": x, "outputs": out, "R": R, "Omega": Omega,
        "target": target, "phase_next": phase_next,
    }


def _cpg_step_reference(model, data, genome, config, layout, phase, sensors, light, control_dt,
                        slots):
    p = layout.unpack(genome)
    x = cpg_inputs_reference(model, data, sensors, light)
    where = np.arange(model.nu) if slots is None else np.asarray(slots[0])
    limit = np.array([np.max(np.abs(model.jnt_range[model.actuator_trnid[i, 0]]))
                      for i in range(model.nu)])
    A = p["A"][where] + p["Ka"][where] * x[0]
    z = phase + p["phi"][where]
    t = np.tanh(A * np.sin(z) + p["B"][where] + p["Ky"][where] * x[0] + p["Kp"][where] * x[1])
    w = config.omega_max * 0.5 * (np.tanh(p["g"]) + 1)
    ff = np.clip(limit * (1 - t * t) * A * w * np.cos(z), -config.r_max, config.r_max)
    out = np.zeros(layout.n_out)
    out[2 * where], out[2 * where + 1] = t, ff
    return {"inputs": x, "outputs": out, "R": A.copy(), "Omega": np.full(model.nu, w),
            "target": limit * t, "feedforward": ff, "phase_next": phase + w * control_dt}
