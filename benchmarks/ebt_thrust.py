"""The reactive thrust of a prescribed travelling wave against elongated-body theory.

The eel is towed at a constant speed U along its axis (its head on a slide, held at U by a stiff
velocity servo: no lateral recoil, no yaw) in a water of added mass only, then of added mass and
shedding (no pressure drag, no friction: the only axial force left is the reactive one), while
stiff position servos hold its hinges on theta_i(t) = A sin(2 pi f t - i lag). The mean force the
tow servo pulls against, over whole beats after a start-up, is the mean thrust. Elongated-body
theory (Lighthill 1960) predicts it from the tail alone: T = 1/2 m(L) <h_t^2 - U^2 h_x^2>, h the
tail tip's lateral position, h_t its lateral speed, h_x the slope of the last segment, m(L) =
rho pi (H/2)^2 the added mass per length of the tail's section of height H (a flat plate's, the
one the shedding term uses). Its assumption is a small amplitude: the tail's lateral speed small
beside U.

Measured (docs/water.md, "Shedding"): the added mass alone gives no mean thrust (a body in
potential flow whose motion is periodic carries a periodic fluid impulse); with the shedding term
the mean thrust tends to elongated-body theory's times the tail box's Helmbold factor (0.986) as
the tail's flow angle falls, and fades where the flow leaves the edge at 45 degrees or more. The
theory's m(L) is the shedding term's own, so the limit checks the implementation and the
Kirchhoff part's zero mean, not the theory. Usage:
python benchmarks/ebt_thrust.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import replace

import mujoco
import numpy as np

from aquaevo.creature import EelDesign
from aquaevo.task.world import EpisodeSettings, build_spec
from aquaevo.water import WaterConfig

ADDED_MASS = WaterConfig(added_mass=True, cd_box=0.0, cd_sphere=0.0)
SHEDDING = replace(ADDED_MASS, shedding=True)


def towed_eel(water: WaterConfig, refine: int = 4) -> mujoco.MjModel:
    """The eel with its head on a slide (a velocity servo, the last actuator) and position servos
    on its hinges, at 1/refine of its own step."""
    settings = EpisodeSettings(creature=EelDesign(), water=water)
    spec = build_spec(settings, brain=False)
    head = spec.body("seg0")
    spec.delete(spec.joint("root"))
    head.add_joint(name="tow", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    for servo in spec.actuators:
        servo.set_to_position(kp=30.0, kv=1.0)
        servo.ctrlrange = [-10.0, 10.0]
        servo.forcerange = [-1e3, 1e3]
    tow = spec.add_actuator(name="tow", target="tow", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    tow.set_to_velocity(kv=40.0)
    for body in spec.bodies:
        body.simple = 0
    model = spec.compile()
    model.opt.timestep /= refine
    return model


def mean_thrust(water: WaterConfig, amplitude: float, speed: float, *, lag: float = 0.8,
                frequency: float = 1.0, beats: int = 6, refine: int = 4) -> dict:
    """The measured mean thrust (N), elongated-body theory's for the measured tail motion, and
    the tail's largest flow angle tan^-1(|h_t| / U) (deg)."""
    model = towed_eel(water, refine)
    data = mujoco.MjData(model)
    n, dt, w = model.nu - 1, model.opt.timestep, 2 * math.pi * frequency
    data.qvel[model.jnt_dofadr[model.actuator_trnid[n, 0]]] = speed
    tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
    last = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"seg{n}")
    start, steps = round(2 / frequency / dt), round(beats / frequency / dt)
    force, ht, hx = [], [], []
    prev = None
    for k in range(start + steps):
        for i in range(n):
            data.ctrl[i] = amplitude * math.sin(w * data.time - i * lag)
        data.ctrl[n] = speed
        mujoco.mj_step(model, data)
        if k >= start:
            force.append(data.actuator_force[n])
            z = data.site_xpos[tip, 2]
            if prev is not None:
                ht.append((z - prev) / dt)
                axis = data.xmat[last].reshape(3, 3)[:, 0]
                hx.append(axis[2] / axis[0])
            prev = z
    height = 2 * model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"box{n}")][1]
    per_length = water.density * math.pi * (height / 2) ** 2
    ht, hx = np.array(ht), np.array(hx)
    ebt = 0.5 * per_length * (np.mean(ht**2) - speed**2 * np.mean(hx**2))
    angle = math.degrees(math.atan2(np.abs(ht).max(), speed))
    return {"thrust": -float(np.mean(force)), "ebt": float(ebt), "tail_flow_angle_deg": angle}


CASES = ((0.01, 1.0), (0.02, 1.0), (0.01, 0.3), (0.02, 0.6), (0.05, 0.3), (0.1, 0.3), (0.05, 0.1),
         (0.05, 0.0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args()
    rows = []
    for amplitude, speed in CASES:
        kirchhoff = mean_thrust(ADDED_MASS, amplitude, speed)
        shed = mean_thrust(SHEDDING, amplitude, speed)
        rows.append({"amplitude_rad": amplitude, "speed_m_s": speed,
                     "tail_flow_angle_deg": shed["tail_flow_angle_deg"],
                     "added_mass_N": kirchhoff["thrust"], "shedding_N": shed["thrust"],
                     "ebt_N": shed["ebt"]})
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print("| A (rad) | U (m/s) | tail's largest flow angle | added mass only (N) | "
          "added mass + shedding (N) | EBT (N) | ratio |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['amplitude_rad']} | {r['speed_m_s']} | {r['tail_flow_angle_deg']:.0f} deg | "
              f"{r['added_mass_N']:+.5f} | {r['shedding_N']:+.5f} | {r['ebt_N']:+.5f} | "
              f"{r['shedding_N'] / r['ebt_N']:.3f} |")


if __name__ == "__main__":
    main()
