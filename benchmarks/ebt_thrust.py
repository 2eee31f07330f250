"""The reactive thrust of a prescribed small-amplitude wave against elongated-body theory.

The eel is towed at a constant speed U along its axis (its head on a slide, held at U by a stiff
velocity servo: no lateral recoil, no yaw) in a water with added mass only (no pressure drag, no
friction: the only axial force left is the Kirchhoff fluid's, the reactive one), while its hinges
follow theta_i(t) = A sin(2 pi f t - i lag). The mean force the tow servo must pull against,
over whole beats after a start-up, is the mean thrust. Elongated-body theory (Lighthill 1960)
predicts it from the tail alone: T = 1/2 m_a(L) <h_t^2 - U^2 h_x^2>, h the tail tip's lateral
position, h_t its lateral speed, h_x the slope of the last segment, m_a(L) the added mass per
length of the tail's section: rho pi (H/2)^2 for a section of height H (a flat plate's), or this
water's own (the last segment's lateral added mass over its length). Prints both for a few
amplitudes and speeds. Measured (docs/water.md, "Added mass"): no mean thrust. A body in potential
flow whose motion is periodic carries a periodic fluid impulse, so its mean force is zero (the
Kirchhoff fluid sheds nothing); elongated-body theory's thrust is the momentum the tail sheds into
the wake, which this water does not model. Usage: python benchmarks/ebt_thrust.py
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from aquaevo.creature import EelDesign
from aquaevo.task.world import EpisodeSettings, build_spec
from aquaevo.water import WaterConfig
from aquaevo.water.added_mass import geom_added_mass

WATER = WaterConfig(added_mass=True, cd_box=0.0, cd_sphere=0.0)


def towed_eel(speed: float):
    settings = EpisodeSettings(creature=EelDesign(), water=WATER)
    spec = build_spec(settings, brain=False)
    head = spec.body("seg0")
    spec.delete(spec.joint("root"))
    head.add_joint(name="tow", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    tow = spec.add_actuator(name="tow", target="tow", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    tow.set_to_velocity(kv=40.0)  # (its rate kv / m, ~20 /s, within RK4's stability)
    for body in spec.bodies:
        body.simple = 0
    model = spec.compile()
    return settings, model


def measure(amplitude: float, frequency: float, lag: float, speed: float, beats: int = 6):
    settings, model = towed_eel(speed)
    data = mujoco.MjData(model)
    n = settings.creature.n_actuators
    hinges = [model.actuator_trnid[i, 0] for i in range(n)]
    tow = model.nu - 1
    dt, w = model.opt.timestep, 2 * math.pi * frequency
    data.qvel[model.jnt_dofadr[model.actuator_trnid[tow, 0]]] = speed
    tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
    last = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"seg{n}")
    start, steps = round(2 / frequency / dt), round(beats / frequency / dt)
    force, ht2, hx2 = [], [], []
    prev = None
    for k in range(start + steps):
        t = data.time
        for i in range(len(hinges)):  # the servos follow the wave's joint speeds
            data.ctrl[i] = amplitude * w * math.cos(w * t - i * lag)
        data.ctrl[tow] = speed
        mujoco.mj_step(model, data)
        if k >= start:
            force.append(data.actuator_force[tow])
            z = data.site_xpos[tip, 2]
            if prev is not None:
                ht2.append(((z - prev) / dt) ** 2)
                axis = data.xmat[last].reshape(3, 3)[:, 0]
                hx2.append((axis[2] / axis[0]) ** 2)
            prev = z
    # the tail's added mass per length: a plate of the tail's height, and this water's own
    height = 2 * model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"box{n}")]
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"box{n}")
    am, _ = geom_added_mass(model, g, WATER.density)
    per_length = {"plate": WATER.density * math.pi * (height[1] / 2) ** 2,
                  "water": am[2] / height[0]}
    bracket = np.mean(ht2) - speed**2 * np.mean(hx2)
    return -float(np.mean(force)), {k: 0.5 * v * bracket for k, v in per_length.items()}


def main() -> None:
    print("| A (rad) | f (Hz) | lag (rad) | U (m/s) | measured T (N) | EBT, plate m_a (N) | "
          "EBT, this water's m_a (N) |")
    print("|---|---|---|---|---|---|---|")
    for amplitude, speed in ((0.05, 0.0), (0.1, 0.0), (0.05, 0.3), (0.1, 0.3)):
        measured, ebt = measure(amplitude, 1.0, 0.8, speed)
        print(f"| {amplitude} | 1.0 | 0.8 | {speed} | {measured:+.4f} | {ebt['plate']:+.4f} | "
              f"{ebt['water']:+.4f} |")


if __name__ == "__main__":
    main()
