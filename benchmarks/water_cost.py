"""Cost per physics step of the water plugin against MuJoCo's built-in ellipsoid fluid model.

One run, one thread, the same flatfish-sized model (4 boxes in a chain, 2 sphere eyes, 3 hinge
velocity servos) and the same open-loop motion (a travelling sine wave of joint-speed commands,
stepped natively by mujoco.rollout), under three media:
  bare     : no fluid at all (the floor)
  plugin   : aquaevo.water (buoyancy + exact face-integrated drag)
  builtin  : MuJoCo's ellipsoid fluid model (opt.density, fluidshape="ellipsoid") with gravcomp=1
             standing in for the buoyancy it lacks
Prints steps/s for each, the added cost per step of each medium, and their ratio.
Usage: python benchmarks/water_cost.py [--json] [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np
from mujoco import rollout

from aquaevo.water import WaterConfig, add_water

# (half length along x, half thickness along y, half width along z) of head..tail, m
SEGMENTS = ((0.15, 0.02, 0.20), (0.125, 0.0175, 0.17), (0.11, 0.015, 0.14), (0.10, 0.01, 0.10))
EYE_RADIUS = 0.03
RHO = WaterConfig().density


def flatfish_like(medium: str) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.option.gravity = [0, -9.80665, 0]
    spec.option.timestep = 1 / 480
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if medium == "plugin":
        add_water(spec)
    elif medium == "builtin":
        spec.option.density = RHO
        spec.option.viscosity = 0.0
    parent, x = spec.worldbody, 0.0
    for i, (hx, hy, hz) in enumerate(SEGMENTS):
        body = parent.add_body(name=f"seg{i}", pos=[x, 5.0 if i == 0 else 0.0, 0])
        if i == 0:
            body.add_freejoint()
        else:
            body.add_joint(name=f"j{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                           pos=[hx, 0, 0], range=[-60, 60])  # degrees
        geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz], density=RHO)
        bodies_geoms = [(body, geom)]
        if i == 0:
            for side in (-1, 1):
                eye = body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[EYE_RADIUS, 0, 0],
                                    pos=[0.6 * hx, hy + EYE_RADIUS * 0.5, side * 0.5 * hz],
                                    density=RHO)
                bodies_geoms.append((body, eye))
        if medium == "builtin":
            body.gravcomp = 1.0
            for _, g in bodies_geoms:
                g.fluid_ellipsoid = 1.0
        parent = body
        nxt = SEGMENTS[i + 1][0] if i + 1 < len(SEGMENTS) else 0
        x = -(hx + nxt)
    for i in range(1, len(SEGMENTS)):
        act = spec.add_actuator(name=f"m{i}", target=f"j{i}",
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=10.0)
        act.forcelimited = True
        act.forcerange = [-20, 20]
    return spec.compile()


def controls(nstep: int, timestep: float) -> np.ndarray:
    t = np.arange(nstep) * timestep
    phases = np.array([0.0, 1.0, 2.0])
    return 8.0 * np.sin(2 * np.pi * 1.2 * t[:, None] - phases[None, :])


def steps_per_second(model: mujoco.MjModel, ctrl: np.ndarray, repeats: int) -> float:
    data = mujoco.MjData(model)
    state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        rollout.rollout(model, data, state[None], ctrl[None])
        best = min(best, time.perf_counter() - start)
    return len(ctrl) / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=15.0, help="simulated time per episode")
    args = parser.parse_args()
    models = {m: flatfish_like(m) for m in ("bare", "plugin", "builtin")}
    ctrl = controls(round(args.seconds / models["bare"].opt.timestep), models["bare"].opt.timestep)
    # interleave the media across repeats so that machine noise hits them alike
    rates = {m: 0.0 for m in models}
    for _ in range(args.repeats):
        for name, model in models.items():
            rates[name] = max(rates[name], steps_per_second(model, ctrl, 1))
    cost = {m: 1e6 / rates[m] - 1e6 / rates["bare"] for m in ("plugin", "builtin")}
    result = {
        "bare_steps_per_s": rates["bare"],
        "plugin_steps_per_s": rates["plugin"],
        "builtin_fluid_steps_per_s": rates["builtin"],
        "plugin_cost_us_per_step": cost["plugin"],
        "builtin_fluid_cost_us_per_step": cost["builtin"],
        "plugin_to_builtin_speed_ratio": rates["plugin"] / rates["builtin"],
        "plugin_to_builtin_cost_ratio": cost["plugin"] / cost["builtin"],
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"steps/s, one thread, {len(ctrl)} steps of {models['bare'].opt.timestep:.6f} s")
    for m in ("bare", "plugin", "builtin"):
        print(f"  {m:8s} {rates[m]:>10,.0f}")
    print(f"added cost per step: plugin {cost['plugin']:.2f} us, builtin {cost['builtin']:.2f} us")
    print(f"plugin / builtin steps/s: {result['plugin_to_builtin_speed_ratio']:.2f} "
          f"(>= 1 means the plugin is not slower)")


if __name__ == "__main__":
    main()
