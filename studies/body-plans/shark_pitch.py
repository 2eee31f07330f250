"""What the shark's pectoral fins do to its depth and pitch, with a swim made by hand.

The three body hinges beat a 2 Hz travelling wave (each servo's target angle 0.5 sin(4 pi t - i
0.8) rad, followed by a feed-forward speed and a stiff loop); both fins are held at one angle by
a stiff loop on their servos; 8 s from the task's start, no brain. Prints, per fin angle, how far
the head moved forward (x), up (y) and sideways (z), its pitch at the end and the largest roll on
the way; then the same swim turning (the hinges' mean bent by +-0.3 rad, fins level). In the
paper's water and the physical one (examples/water.toml's terms). --design first: the shark's
first design (span 0.14 m, root 0.07 m behind the fore-body's centre, +-30 deg, the fish's
ballast 0.5), for studies/body-plans/README.md's comparison.
Usage: python studies/body-plans/shark_pitch.py [--design first] [--json]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

import mujoco
import numpy as np

from aquaevo.creature import creature_named
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water.config import PHYSICAL

FIRST = {"fin": (0.10, 0.008, 0.14), "fin_forward": -0.07, "fin_range": 30.0, "ballast": 0.5}


def swim(model, names, head, fin_deg: float, offset: float = 0.0, seconds: float = 8.0,
         lag: float = 0.8) -> dict:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    p0 = data.xpos[head].copy()
    roll = 0.0
    w = 4 * np.pi
    for k in range(int(round(seconds / model.opt.timestep))):
        t = k * model.opt.timestep
        R = data.xmat[head].reshape(3, 3)
        roll = max(roll, abs(np.degrees(np.arcsin(np.clip(R[1, 2], -1, 1)))))
        for i, name in enumerate(names):
            q = data.qpos[model.jnt_qposadr[model.actuator_trnid[i, 0]]]
            if name.startswith("m_fin"):
                data.ctrl[i] = 10 * (np.radians(fin_deg) - q)
            else:
                j = int(name[1:]) - 1
                target = 0.5 * np.sin(w * t - j * lag) + offset
                data.ctrl[i] = 0.5 * w * np.cos(w * t - j * lag) + 10 * (target - q)
        mujoco.mj_step(model, data)
    d = data.xpos[head] - p0
    R = data.xmat[head].reshape(3, 3)
    return {"fin_deg": fin_deg, "offset_rad": offset, "forward_m": float(d[0]),
            "up_m": float(d[1]), "side_m": float(d[2]),
            "pitch_deg": float(np.degrees(np.arcsin(R[1, 0]))), "max_roll_deg": roll}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", choices=["default", "first"], default="default")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    creature = creature_named("shark")
    if args.design == "first":
        creature = replace(creature, **FIRST)
    rows = []
    for water in ("paper", "physical"):
        settings = EpisodeSettings(creature=creature)
        if water == "physical":
            settings = replace(settings, water=replace(settings.water, **PHYSICAL))
        model = build_world(settings, brain=False).model
        names = [model.actuator(i).name for i in range(model.nu)]
        head = model.body(creature.body_names[0]).id
        fins = sorted({-creature.fin_range + 5, -25.0, 0.0, 25.0, creature.fin_range - 5})
        for fin in fins:
            rows.append({"water": water} | swim(model, names, head, fin))
        for offset in (-0.3, 0.3):
            rows.append({"water": water} | swim(model, names, head, 0.0, offset))
    if args.json:
        print(json.dumps({"design": args.design, "rows": rows}, indent=2))
        return
    for r in rows:
        what = (f"fins {r['fin_deg']:+5.1f} deg" if r["offset_rad"] == 0
                else f"turning {r['offset_rad']:+.1f} rad")
        print(f"{r['water']:8s} {what:18s} forward {r['forward_m']:+.2f} m, up {r['up_m']:+.2f} m, "
              f"side {r['side_m']:+.2f} m, pitch {r['pitch_deg']:+5.1f} deg, "
              f"max roll {r['max_roll_deg']:4.1f} deg")


if __name__ == "__main__":
    main()
