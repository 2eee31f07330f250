"""How the ray steers in both planes, with a swim made by hand (no brain, 8 s from the task's
start): both flaps beat +-25 deg at 2 Hz about a mean angle (each servo's target angle
bias + 25 sin(4 pi t) deg, followed by a feed-forward speed and a stiff loop), its rear parts
sprung (the default ray). A mean angle up or down (both fins alike) tilts its thrust and pitches
it, so it climbs or dives; one fin beating at half the other's amplitude turns it. Prints how
far it went forward (x), up (y) and sideways (z), its nose pitch at the end (deg, + up) and its
heading change (deg), in the paper's water and the physical one (examples/water.toml's terms).
Usage: python studies/body-plans/ray_steer.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math

import mujoco
import numpy as np

from aquaevo.creature import RayDesign
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water import WaterConfig
from aquaevo.water.config import PHYSICAL

AMPLITUDE_DEG = 25.0
CASES = (("level", 0.0, 1.0), ("mean flap 15 deg down", -15.0, 1.0),
         ("mean flap 15 deg up", 15.0, 1.0), ("right fin at half amplitude", 0.0, 0.5))


def swim(model, bias_deg: float, right_scale: float, seconds: float = 8.0) -> dict:
    data = mujoco.MjData(model)
    joints = [model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in range(model.nu)]
    w, amp, bias = 4 * math.pi, math.radians(AMPLITUDE_DEG), math.radians(bias_deg)
    start = data.qpos[:3].copy()
    for _ in range(round(seconds / model.opt.timestep)):
        ctrl = []
        for joint, scale in zip(joints, (1.0, right_scale), strict=True):
            target = bias + scale * amp * math.sin(w * data.time)
            ctrl.append(scale * amp * w * math.cos(w * data.time)
                        + 20.0 * (target - data.qpos[joint]))
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
    frame = data.xmat[1].reshape(3, 3)  # the disc's axes in the world (y up)
    nose = frame[:, 0]
    return {"forward_m": float(data.qpos[0] - start[0]), "up_m": float(data.qpos[1] - start[1]),
            "sideways_m": float(data.qpos[2] - start[2]),
            "pitch_deg": math.degrees(math.asin(float(np.clip(nose[1], -1, 1)))),
            "heading_deg": math.degrees(math.atan2(-nose[2], nose[0]))}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    out = {}
    for name, water in (("paper", WaterConfig()), ("physical", WaterConfig(**PHYSICAL))):
        model = build_world(EpisodeSettings(creature=RayDesign(), water=water), brain=False).model
        out[name] = {case: swim(model, bias, scale) for case, bias, scale in CASES}
    if args.json:
        print(json.dumps(out, indent=1))
        return
    for name, cases in out.items():
        for case, r in cases.items():
            print(f"{name:8s} {case:28s} forward {r['forward_m']:+.2f} m, up {r['up_m']:+.2f} m, "
                  f"sideways {r['sideways_m']:+.2f} m, pitch {r['pitch_deg']:+.1f} deg, "
                  f"heading {r['heading_deg']:+.1f} deg")


if __name__ == "__main__":
    main()
