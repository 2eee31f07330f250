"""``aquaevo bench``: side-by-side throughput of the simulation, in one run, on one motion.

One closed-loop episode of a genome drawn from the GA's initial distribution is recorded (its
actuator commands at every physics step); then, on one thread, the same commands are replayed
natively (``mujoco.rollout``) in the world without water (bare), with the water plugin, and with
MuJoCo's built-in ellipsoid fluid model plus ``gravcomp`` standing in for buoyancy; and the episode
is run closed-loop (water + brain plugin). Then a population is evaluated on all threads.
Machines are noisy: the ratios, taken in one run, are the figures to compare.
"""

from __future__ import annotations

import contextlib
import os
import time
from dataclasses import replace

import mujoco
import numpy as np
from mujoco import rollout

from aquaevo._native import engine_timers_off
from aquaevo.evaluate import Evaluator
from aquaevo.optim.factory import initial_sampler as experiment_sampler
from aquaevo.optim.ga import GASettings
from aquaevo.task.world import EpisodeSettings, build_spec, build_world
from aquaevo.water.config import PHYSICAL

# the keys of `aquaevo bench --json` (a contract)
KEYS = (
    "bare_steps_per_s", "water_steps_per_s", "builtin_fluid_steps_per_s",
    "closed_loop_steps_per_s", "ratio_closed_loop_to_bare", "episodes_per_s", "threads",
    "paper_experiment_seconds_estimate", "gymnasium_swimmer_steps_per_s", "bare_limit_seconds",
    "gymnasium_vector_steps_per_s", "gymnasium_sync_vector_steps_per_s",
    "gymnasium_physics_limit_steps_per_s", "physical_water_steps_per_s",
    "bare_steps_per_s_timers_off", "closed_loop_steps_per_s_timers_off",
    "ratio_closed_loop_to_bare_timers_off",
    "coevolution_generation_s", "fixed_body_generation_s",
)


def initial_genome(size: int, n_act: int, rng: np.random.Generator,
                   sigma: float = GASettings().init_sigma) -> np.ndarray:
    """One genome from the GA's initial distribution (the sampler a run uses): weights
    N(0, sigma^2), phases U[0, 2 pi)."""
    return experiment_sampler(n_act, sigma)(rng, 1, size)[0]


def builtin_fluid_spec(settings: EpisodeSettings, *, brain: bool = False) -> mujoco.MjSpec:
    """The world with MuJoCo's ellipsoid fluid model instead of the water plugin, gravcomp
    standing in for the buoyancy it lacks."""
    spec = build_spec(settings, brain=brain, water=False)
    spec.option.density = settings.water.density
    spec.option.viscosity = 0.0
    creature = set(settings.creature.body_names)
    for body in spec.bodies:
        if body.name in creature:
            body.gravcomp = 1.0
    for geom in spec.geoms:
        if geom.parent.name in creature:
            geom.fluid_ellipsoid = 1.0
    return spec


def record_commands(settings: EpisodeSettings, genome: np.ndarray) -> np.ndarray:
    """The actuator commands (nstep, nu) of one closed-loop episode, one row per physics step."""
    world = build_world(settings)
    model, data = world.model, mujoco.MjData(world.model)
    data.userdata[:] = genome
    nstep = settings.task.steps * settings.physics.substeps
    ctrl = np.empty((nstep, model.nu))
    for i in range(nstep):
        mujoco.mj_forward(model, data)  # sets ctrl at control steps (idempotent)
        ctrl[i] = data.ctrl
        mujoco.mj_step(model, data)
    return ctrl


def _rate(model: mujoco.MjModel, nstep: int, control: np.ndarray | None, repeats: int,
          genome: np.ndarray | None = None) -> float:
    data = mujoco.MjData(model)
    if genome is not None:
        data.userdata[:] = genome
    full = np.empty((1, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    # rollout's initial state is FULLPHYSICS; userdata (the genome) stays in data
    mujoco.mj_getState(model, data, full[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        if control is None:
            rollout.rollout(model, data, full, nstep=nstep)
        else:
            rollout.rollout(model, data, full, control[None])
        best = min(best, time.perf_counter() - start)
    return nstep / best


def gymnasium_swimmer_steps_per_s(steps: int = 3000) -> float | None:
    """Physics steps/s of Gymnasium's Swimmer-v5 under random actions (None without gymnasium)."""
    try:
        import gymnasium as gym
    except ImportError:
        return None
    env = gym.make("Swimmer-v5")
    env.reset(seed=0)
    env.action_space.seed(0)
    frame_skip = env.unwrapped.frame_skip
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    rate = steps * frame_skip / (time.perf_counter() - start)
    env.close()
    return rate


def gymnasium_vector_rates(threads: int, num_envs: int = 64, steps: int = 150,
                           repeats: int = 2) -> dict:
    """Env steps/s (control steps, summed over the sub-envs) of ``aquaevo/Flatfish-v0`` under
    random actions: ours (one mujoco.batch, all threads) and Gymnasium's SyncVectorEnv of the same
    env, N = 64 each (None without gymnasium)."""
    try:
        import gymnasium
    except ImportError:
        return {"ours": None, "sync": None}
    import aquaevo.gym.envs  # noqa: F401  (the ids)

    out = {}
    for name, kwargs in (("ours", {"threads": threads}),
                         ("sync", {"vectorization_mode": "sync"})):
        env = gymnasium.make_vec("aquaevo/Flatfish-v0", num_envs=num_envs, **kwargs)
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, (steps, *env.action_space.shape))
        env.reset(seed=0)
        best = np.inf
        for _ in range(repeats):
            start = time.perf_counter()
            for a in actions:
                env.step(a)
            best = min(best, time.perf_counter() - start)
        env.close()
        out[name] = num_envs * steps / best
    return out


def coevolution_rates(threads: int, population: int = 20, repeats: int = 2,
                      seed: int = 0) -> dict:
    """Seconds of one generation of ``population`` new genomes whose bodies evolve (the chain's
    body genes and a padded brain of 8 hidden units with biases, every body compiled anew: the
    worst case, no clone or elite) against the same number of brains on one fixed body (the
    template chain with the same padded brain, one ``mujoco.batch``), the paper's task and
    water, best of ``repeats``."""
    from aquaevo.brain.config import BrainConfig
    from aquaevo.creature.chain import ChainDesign
    from aquaevo.creature.morphology import MorphologySettings
    from aquaevo.evaluate.bodies import BodyEvaluator

    evolving = EpisodeSettings(creature=ChainDesign(), brain=BrainConfig(hidden=8, biases=True),
                               morphology=MorphologySettings(True))
    fixed = replace(evolving, creature=ChainDesign(padded_brain=True),
                    morphology=MorphologySettings())
    rng = np.random.default_rng(seed)
    out = {"coevolution": np.inf, "fixed": np.inf}
    evaluator = Evaluator(fixed, threads=threads)
    for _ in range(repeats):
        genomes = rng.normal(size=(population, evolving.genome_size)) * 0.5
        start = time.perf_counter()
        BodyEvaluator(evolving, threads=threads).evaluate(genomes, reuse=False)
        out["coevolution"] = min(out["coevolution"], time.perf_counter() - start)
        start = time.perf_counter()
        evaluator.evaluate(np.ascontiguousarray(genomes[:, evolving.body_genes:]), reuse=False)
        out["fixed"] = min(out["fixed"], time.perf_counter() - start)
    return out


def paper_episodes(generations: int = 500, population: int = 20, elite: int = 5) -> int:
    """Episodes a run evaluates when unchanged elites keep their fitness: the whole first
    population, then the population less the elite every later generation."""
    return population + (generations - 1) * (population - elite)


def run_bench(settings: EpisodeSettings | None = None, *, threads: int | None = None,
              repeats: int = 3, seed: int = 0, population: int = 20) -> dict:
    settings = settings or EpisodeSettings()
    rng = np.random.default_rng(seed)
    layout = settings.layout
    genome = initial_genome(layout.size, layout.n_act, rng)
    control = record_commands(settings, genome)
    nstep = len(control)
    models = {
        "bare": build_spec(settings, brain=False, water=False).compile(),
        "water": build_spec(settings, brain=False).compile(),
        # the recipe's physical water (examples/water.toml) on the same body and motion
        "physical": build_spec(replace(settings, water=replace(settings.water, **PHYSICAL)),
                               brain=False).compile(),
        "builtin": builtin_fluid_spec(settings).compile(),
        "closed": build_world(settings).model,
    }
    # the bare model and the closed loop also with MuJoCo's stage timers off, as the evaluation
    # steps (aquaevo._native.engine_timers_off: the same results)
    runs = [*models, "bare_off", "closed_off"]
    rates = dict.fromkeys(runs, 0.0)
    for _ in range(repeats):  # interleaved, so that machine noise hits every medium alike
        for name in runs:
            model = models[name.removesuffix("_off")]
            with engine_timers_off() if name.endswith("_off") else contextlib.nullcontext():
                if name.startswith("closed"):
                    r = _rate(model, nstep, None, 1, genome)
                else:
                    r = _rate(model, nstep, control, 1)
            rates[name] = max(rates[name], r)

    threads = threads or os.cpu_count() or 1
    evaluator = Evaluator(settings, threads=threads)
    genomes = np.stack([initial_genome(layout.size, layout.n_act, rng) for _ in range(population)])
    evaluator.evaluate(genomes[:threads], reuse=False)  # warm-up: batch and thread pool
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        evaluator.evaluate(genomes, reuse=False)
        best = min(best, time.perf_counter() - start)
    episodes_per_s = population / best
    vec = gymnasium_vector_rates(threads)
    coevo = coevolution_rates(threads)
    return {
        "bare_steps_per_s": rates["bare"],
        "water_steps_per_s": rates["water"],
        "physical_water_steps_per_s": rates["physical"],
        "builtin_fluid_steps_per_s": rates["builtin"],
        "closed_loop_steps_per_s": rates["closed"],
        "ratio_closed_loop_to_bare": rates["closed"] / rates["bare"],
        "bare_steps_per_s_timers_off": rates["bare_off"],
        "closed_loop_steps_per_s_timers_off": rates["closed_off"],
        "ratio_closed_loop_to_bare_timers_off": rates["closed_off"] / rates["bare_off"],
        "episodes_per_s": episodes_per_s,
        "threads": threads,
        "paper_experiment_seconds_estimate": paper_episodes() / episodes_per_s,
        "gymnasium_swimmer_steps_per_s": gymnasium_swimmer_steps_per_s(),
        # the floor: the experiment's physics steps at the bare model's rate on every thread
        # (same timestep and disabled stages, no water, no brain, perfect thread scaling; the
        # stage timers off, as the evaluation runs)
        "bare_limit_seconds": paper_episodes() * nstep / (rates["bare_off"] * threads),
        "gymnasium_vector_steps_per_s": vec["ours"],
        "gymnasium_sync_vector_steps_per_s": vec["sync"],
        # control steps/s of the bare engine on every thread: the most any env could give
        "gymnasium_physics_limit_steps_per_s": (
            None if vec["ours"] is None else rates["bare"] * threads / settings.physics.substeps),
        "coevolution_generation_s": coevo["coevolution"],
        "fixed_body_generation_s": coevo["fixed"],
        "timestep_s": settings.physics.timestep,
        "steps_per_episode": nstep,
    }


def format_bench(r: dict) -> str:
    def rate(key):
        return "n/a (install the dev extras)" if r[key] is None else f"{r[key]:>12,.0f}"

    lines = [
        f"physics steps/s, one thread, {r['steps_per_episode']} steps of {r['timestep_s']:.6f} s, "
        "one recorded motion:",
        f"  bare (commands replayed, no water)     {rate('bare_steps_per_s')}",
        f"  water plugin (replayed)                {rate('water_steps_per_s')}",
        f"  physical water (replayed)              {rate('physical_water_steps_per_s')}   "
        f"({r['physical_water_steps_per_s'] / r['water_steps_per_s']:.2f} of the paper's)",
        f"  MuJoCo ellipsoid fluid + gravcomp      {rate('builtin_fluid_steps_per_s')}",
        f"  closed loop (water + brain plugin)     {rate('closed_loop_steps_per_s')}",
        f"  ratio closed loop / bare               {r['ratio_closed_loop_to_bare']:>12.2f}",
        f"  the same, MuJoCo's stage timers off    {rate('bare_steps_per_s_timers_off')} bare, "
        f"{r['closed_loop_steps_per_s_timers_off']:,.0f} closed loop: ratio "
        f"{r['ratio_closed_loop_to_bare_timers_off']:.2f}",
        f"  ratio water / built-in fluid           "
        f"{r['water_steps_per_s'] / r['builtin_fluid_steps_per_s']:>12.2f}",
        f"population batch on {r['threads']} threads: {r['episodes_per_s']:.1f} episodes/s",
        f"a generation of 20 bodies that evolve (each compiled): "
        f"{r['coevolution_generation_s']:.2f} s; 20 brains on one fixed body: "
        f"{r['fixed_body_generation_s']:.2f} s "
        f"({r['coevolution_generation_s'] / r['fixed_body_generation_s']:.2f} x)",
        f"paper's experiment ({paper_episodes()} episodes): about "
        f"{r['paper_experiment_seconds_estimate']:.0f} s (bare limit on {r['threads']} threads: "
        f"{r['bare_limit_seconds']:.0f} s)",
        f"peer: Gymnasium Swimmer-v5, random actions: {rate('gymnasium_swimmer_steps_per_s')} "
        "physics steps/s",
        "Gymnasium env steps/s (control steps), aquaevo/Flatfish-v0, 64 envs, random actions:",
        f"  ours (one mujoco.batch)                {rate('gymnasium_vector_steps_per_s')}",
        f"  Gymnasium SyncVectorEnv                {rate('gymnasium_sync_vector_steps_per_s')}",
        f"  physics limit (bare x threads / substeps) "
        f"{rate('gymnasium_physics_limit_steps_per_s')}",
    ]
    return "\n".join(lines)

