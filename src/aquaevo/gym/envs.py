"""Gymnasium environments of aquaevo's tasks, exact to the native evaluation.

``gymnasium.make("aquaevo/Flatfish-v0")`` (and ``Eel-v0``, ``Fish-v0``, ``Shark-v0``, ``Ray-v0``;
registered by ``import aquaevo`` when gymnasium is installed, or by
``gymnasium.make("aquaevo:aquaevo/Flatfish-v0")``).

- One step is one control step (``physics.substeps`` physics steps, 1/60 s by default).
- The observation is the brain's input vector (table 1: per actuator the relative rotation vector
  and angular velocity of the bodies its joint joins, per actuator its initial phase, per eye
  sin/cos of the light's two angles; 29 values for the flatfish), scaled as the brain scales it,
  read from the brain plugin itself (float64, finite bounds).
- The action is the network's output vector in [-1, 1]^(2 n_act), interleaved as the brain's:
  ``a[0::2]`` the R outputs, ``a[1::2]`` the Omega outputs, actuator by actuator (clipped to the
  box), mapped to (R_i, Omega_i) by the brain plugin's own code (``external`` mode: the same
  oscillators, servo guard and fitness; only the network is outside).
- The reward of a step is minus the sum of the eyes' distances to the light after it (the brain's
  own term of eq. (4) at the next control step, state brought up to date with mj_forward): an
  episode's return is -(eq. (4) - its t = 0 term).
- ``steps`` (900) steps, then truncation; a diverged state (non-finite, or a joint faster than
  ``brain.max_speed``: what evaluation scores +inf) terminates (``info["diverged"]``).
- ``render_mode="rgb_array"``: MuJoCo's renderer (``MUJOCO_GL=egl`` headless), the ``follow``
  camera.

``settings={...}`` is a dict shaped like a run's TOML, episode sections only (``water``,
``physics``, ``creature``, ``brain``, ``task``); ``phases=[...]`` the initial phases phi_i (genes
of the genome; default 0).

``gymnasium.make_vec(id, num_envs=N)`` is ``AquaevoVectorEnv``: all N in one ``mujoco.batch``,
equal step for step to N single envs; Gymnasium's default autoreset mode (next step: the step
after a sub-env's episode ended resets it, returning its first observation with reward 0).
"""

from __future__ import annotations

import math

import gymnasium
import mujoco
import numpy as np
from gymnasium import spaces
from mujoco import batch as mj_batch

from aquaevo.brain.reference import state_slices
from aquaevo.evaluate import light_mocap
from aquaevo.evaluate.local import batch_warned, warned
from aquaevo.gym.ids import IDS, PHOTOTAXIS, register  # noqa: F401  (re-exported)
from aquaevo.task.world import EpisodeSettings, build_world

EPISODE_SECTIONS = ("water", "physics", "creature", "brain", "task")
DIVERGED_REWARD = 1e6  # the reward of a step into a diverged state is -this (its distance is
# not finite); the episode then terminates
def episode_settings(creature: str, settings: dict | None) -> EpisodeSettings:
    """The episode of a creature from a TOML-shaped dict; one clear error for a bad setting."""
    from aquaevo.experiment.settings import settings_from_dict

    if not isinstance(settings or {}, dict):
        raise ValueError(f"settings must be a dict of sections, got {settings!r}")
    doc = {k: dict(v) if isinstance(v, dict) else v for k, v in (settings or {}).items()}
    for name in doc:
        if name not in EPISODE_SECTIONS:
            raise ValueError(f"settings has section {name!r}, which is not an episode section; "
                             f"valid sections are: {', '.join(EPISODE_SECTIONS)}")
    section = doc.setdefault("creature", {})
    if not isinstance(section, dict):
        raise ValueError(f"settings['creature'] must be a dict, got {section!r}")
    kind = section.setdefault("kind", creature)
    if kind != creature:
        raise ValueError(f"settings['creature']['kind'] is {kind!r}, but this environment's "
                         f"creature is {creature!r}; make the id of that creature instead")
    return settings_from_dict(doc).episode


def _phases(phases, n: int) -> np.ndarray:
    if phases is None:
        return np.zeros(n)
    p = np.asarray(phases, dtype=np.float64)
    if p.shape != (n,) or not np.all(np.isfinite(p)):
        raise ValueError(f"phases must be {n} finite numbers (rad), one per actuator, got "
                         f"{phases!r}")
    return p.copy()


class _Task:
    """What the single and the vector env share: the world, its spaces, the state slices."""

    def __init__(self, creature: str, settings: dict | None, phases,
                 phototaxis: bool = False) -> None:
        from aquaevo.task.lights import LightDistribution

        self.creature_kind = creature
        self.episode = episode_settings(creature, settings)
        self.world = build_world(self.episode, external=True)
        self.model = self.world.model
        c = self.episode.creature
        self.n_act = c.n_actuators
        self.n_out = 2 * self.n_act
        self.phases = _phases(phases, self.n_act)
        self.slices = state_slices(self.n_act)
        self.steps = self.episode.task.steps
        self.substeps = self.episode.physics.substeps
        self.light_mocap = light_mocap(self.model)
        self.light = np.array(self.episode.task.light, dtype=np.float64)
        self.lights = LightDistribution.of_task(self.episode.task) if phototaxis else None
        bounds = self.bounds()
        self.observation_space = spaces.Box(-bounds, bounds, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (self.n_out,), dtype=np.float64)

    def bounds(self) -> np.ndarray:
        """Finite bounds of the inputs: angles over their joint's limit can reach pi / limit,
        angular speeds max_speed (before a state counts as diverged), the rest [-1, 1]."""
        b = self.episode.brain
        model = self.model
        out = []
        for i in range(self.n_act):
            j = model.actuator_trnid[i, 0]
            lim = math.pi
            if model.jnt_limited[j]:
                lim = max(abs(model.jnt_range[j, 0]), abs(model.jnt_range[j, 1])) or math.pi
            sa = 1 / lim if b.normalize else 1.0
            sw = 1 / b.r_max if b.normalize and b.r_max > 0 else 1.0
            out += [math.pi * sa] * 3 + [b.max_speed * sw] * 3
        out += [1.0 if b.normalize else 1e6] * self.n_act  # the phases
        out += [1.0] * (4 * len(self.episode.creature.sensor_names))
        return np.array(out, dtype=np.float64)

    def draw_light(self, rng: np.random.Generator) -> np.ndarray:
        """The episode's light: the task's, or (Phototaxis) one drawn from its distribution."""
        if self.lights is None:
            return self.light
        return self.lights.sample(rng, 1, self.episode.task.start)[0]

    def userdata(self, action: np.ndarray) -> np.ndarray:
        return np.concatenate([action, self.phases])

    def check_action(self, action, shape) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got {a.shape}")
        return np.clip(a, -1.0, 1.0)


class AquaevoEnv(gymnasium.Env):
    """One creature, the paper's task; see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}

    def __init__(self, creature: str = "flatfish", settings: dict | None = None,
                 phases=None, render_mode: str | None = None, width: int = 640,
                 height: int = 480, phototaxis: bool = False) -> None:
        import copy

        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        self._args = {"creature": creature, "settings": copy.deepcopy(settings),
                      "phases": phases,
                      "render_mode": render_mode, "width": width, "height": height,
                      "phototaxis": phototaxis}
        self.task = _Task(creature, settings, phases, phototaxis)
        self.observation_space = self.task.observation_space
        self.action_space = self.task.action_space
        self.metadata = {**self.metadata,
                         "render_fps": round(1 / self.task.episode.physics.control_dt)}
        self.render_mode = render_mode
        self._size = (height, width)
        self._renderer = None
        self.data = mujoco.MjData(self.task.model)
        self.t = 0
        self.light = self.task.light.copy()

    def _obs(self) -> np.ndarray:
        state = self.data.plugin_state[self.task.world.brain_state]
        b = self.task.observation_space.high
        return np.clip(state[self.task.slices["inputs"]], -b, b)  # (a new array)

    def _state(self) -> np.ndarray:
        return self.data.plugin_state[self.task.world.brain_state]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        task, data = self.task, self.data
        mujoco.mj_resetData(task.model, data)
        data.userdata[:] = task.userdata(np.zeros(task.n_out))
        self.light = task.draw_light(self.np_random)
        data.mocap_pos[task.light_mocap] = self.light
        mujoco.mj_forward(task.model, data)
        self.t = 0
        return self._obs(), {"distance": float(self._state()[task.slices["dist"]]),
                             "light": self.light.copy()}

    def step(self, action):
        task, data = self.task, self.data
        data.userdata[: task.n_out] = task.check_action(action, (task.n_out,))
        failed = False
        try:
            mujoco.mj_step(task.model, data, nstep=task.substeps)
            mujoco.mj_forward(task.model, data)  # the next control step's inputs and distance
        except mujoco.FatalError:  # what evaluation scores as diverged (+inf)
            failed = True
        self.t += 1
        st = self._state()
        dist = float(st[task.slices["dist"]])
        diverged = (failed or bool(st[task.slices["diverged"]]) or not math.isfinite(dist)
                    or warned(data))
        reward = -dist if math.isfinite(dist) else -DIVERGED_REWARD
        return (self._obs(), reward, diverged, self.t >= task.steps and not diverged,
                {"distance": dist, "diverged": diverged})

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.task.model, *self._size)
        self._renderer.update_scene(self.data, camera="follow")
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # pickling: the constructor's arguments and the episode's state (MuJoCo's full state)
    def __getstate__(self) -> dict:
        spec = mujoco.mjtState.mjSTATE_INTEGRATION  # qpos ... plugin state, userdata, mocap
        state = np.empty(mujoco.mj_stateSize(self.task.model, spec))
        mujoco.mj_getState(self.task.model, self.data, state, spec)
        return {"args": self._args, "state": state, "t": self.t, "light": self.light,
                "np_random": self._np_random, "np_random_seed": self._np_random_seed}

    def __setstate__(self, s: dict) -> None:
        self.__init__(**s["args"])
        mujoco.mj_setState(self.task.model, self.data, s["state"],
                           mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(self.task.model, self.data)
        self.t, self.light = s["t"], s["light"]
        self._np_random, self._np_random_seed = s["np_random"], s["np_random_seed"]


class AquaevoVectorEnv(gymnasium.vector.VectorEnv):
    """N environments of one id in one ``mujoco.batch`` (threads: all cores by default)."""

    metadata = {"autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, creature: str = "flatfish", settings: dict | None = None,
                 phases=None, threads: int | None = None, render_mode: str | None = None,
                 phototaxis: bool = False) -> None:
        import os

        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("the vector env does not render; render a single env")
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                    or threads < 1):
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        self.task = _Task(creature, settings, phases, phototaxis)
        self.num_envs = num_envs
        self._rngs = [np.random.default_rng() for _ in range(num_envs)]
        self.single_observation_space = self.task.observation_space
        self.single_action_space = self.task.action_space
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self.threads = threads or os.cpu_count() or 1
        self.batch = mj_batch.Batch(self.task.model, nsim=num_envs,
                                    nthread=min(self.threads, num_envs))
        self.t = np.zeros(num_envs, np.int64)
        self._autoreset = np.zeros(num_envs, bool)

    def _state(self) -> np.ndarray:
        return self.batch.bind("plugin_state")[:, self.task.world.brain_state]

    def _obs(self) -> np.ndarray:
        b = self.task.observation_space.high
        return np.clip(self._state()[:, self.task.slices["inputs"]], -b, b)

    def _reset_ids(self, ids: np.ndarray) -> None:
        task, batch = self.task, self.batch
        batch.reset(ids=ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        ud = batch.bind("userdata")
        ud[ids] = task.userdata(np.zeros(task.n_out))
        mocap = batch.bind("mocap_pos")
        for i in ids:
            mocap[i, task.light_mocap, :] = task.draw_light(self._rngs[i])
        batch.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self.t[ids] = 0

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """``seed``: sub-env i is seeded with seed + i (a list: one each), as Gymnasium's own
        vector envs seed theirs."""
        if seed is not None:
            seeds = (list(seed) if isinstance(seed, list | tuple)
                     else [seed + i for i in range(self.num_envs)])
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset needs {self.num_envs} seeds, got {len(seeds)}")
            super().reset(seed=seeds[0])
            self._rngs = [gymnasium.utils.seeding.np_random(s)[0] for s in seeds]
        else:
            super().reset()
        self._reset_ids(np.arange(self.num_envs))
        self._autoreset[:] = False
        return self._obs(), self._info()

    def _info(self) -> dict:
        mocap = self.batch.bind("mocap_pos")
        return {"distance": self._state()[:, self.task.slices["dist"]].copy(),
                "light": mocap[:, self.task.light_mocap, :].copy()}

    def step(self, actions):
        task, batch = self.task, self.batch
        actions = task.check_action(actions, (self.num_envs, task.n_out))
        again = np.flatnonzero(self._autoreset)
        live = np.flatnonzero(~self._autoreset)
        reward = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, bool)
        truncated = np.zeros(self.num_envs, bool)
        if len(live):
            ud = batch.bind("userdata")
            ud[live, : task.n_out] = actions[live]
            failed = np.zeros(self.num_envs, bool)
            try:  # the velocity stage runs the brain's control step: inputs and distance
                batch.step(ids=live, nstep=task.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
            except mj_batch.SimulationError as err:
                failed[err.ids] = True
            self.t[live] += 1
            st = self._state()
            dist = st[:, task.slices["dist"]]
            diverged = ((st[:, task.slices["diverged"]] != 0) | ~np.isfinite(dist) | failed
                        | batch_warned(batch))
            reward[live] = np.where(np.isfinite(dist[live]), -dist[live], -DIVERGED_REWARD)
            terminated[live] = diverged[live]
            truncated[live] = (self.t[live] >= task.steps) & ~diverged[live]
        if len(again):
            self._reset_ids(again)
        obs = self._obs()
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, self._info()
