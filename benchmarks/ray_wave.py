"""The ray's fins driven by hand: both flaps and bends +-A deg at f Hz, the bend a quarter beat
(or ``lag``) behind the flap (a wave from the leading to the trailing edge), 8 s from the task's
start, no brain; how far it swims in the paper's water and the physical one (examples/water.toml's
terms). The 1 Hz, +-30 deg case is tests/test_swimmers.py's; 2 Hz is the brain's fastest.
Usage: python benchmarks/ray_wave.py
"""

from __future__ import annotations

import math

import mujoco

from aquaevo.creature import RayDesign
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water import WaterConfig
from aquaevo.water.config import PHYSICAL

CASES = ((1, 30, 90), (2, 30, 90), (2, 38, 90), (2, 38, 60))  # (Hz, deg, lag deg)


def travel(model, f: float, amp_deg: float, lag_deg: float, seconds: float = 8.0) -> float:
    data = mujoco.MjData(model)
    w, a = 2 * math.pi * f, math.radians(amp_deg)
    for _ in range(round(seconds / model.opt.timestep)):
        flap = a * w * math.cos(w * data.time)
        bend = a * w * math.cos(w * data.time - math.radians(lag_deg))
        data.ctrl[:] = [flap, bend, flap, bend]
        mujoco.mj_step(model, data)
    return float(data.qpos[0])


def main() -> None:
    for name, water in (("paper", WaterConfig()), ("physical", WaterConfig(**PHYSICAL))):
        model = build_world(EpisodeSettings(creature=RayDesign(), water=water), brain=False).model
        for f, amp, lag in CASES:
            print(f"{name:8s} {f} Hz, +-{amp} deg, bend {lag} deg behind: "
                  f"{travel(model, f, amp, lag):.2f} m in 8 s")


if __name__ == "__main__":
    main()
