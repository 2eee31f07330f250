"""The ray's fins driven by hand, 8 s from the task's start, no brain; how far it swims in the
paper's water and the physical one (examples/water.toml's terms). The active ray (``bend =
"active"``, four servos): both flaps and bends +-A deg at f Hz, the bend a quarter beat (or
``lag``) behind the flap (a wave from the leading to the trailing edge); the 1 Hz, +-30 deg case
is tests/test_swimmers.py's. The passive ray (the default): both flaps +-38 deg at 2 Hz, the
sprung rear parts' natural frequency swept (studies/body-plans/README.md's table; 30 Hz: a rigid
fin). 2 Hz is the brain's fastest. Usage: python studies/body-plans/ray_wave.py"""

from __future__ import annotations

import math

import mujoco

from aquaevo.creature import RayDesign
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water import WaterConfig
from aquaevo.water.config import PHYSICAL

CASES = ((1, 30, 90), (2, 30, 90), (2, 38, 90), (2, 38, 60))  # (Hz, deg, lag deg)
BEND_FREQUENCIES = (2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 30.0)  # Hz, the passive rear parts'


def travel(model, f: float, amp_deg: float, lag_deg: float | None,
           seconds: float = 8.0) -> float:
    """Metres forward; ``lag_deg`` None: the flaps only (the passive ray's two servos)."""
    data = mujoco.MjData(model)
    w, a = 2 * math.pi * f, math.radians(amp_deg)
    for _ in range(round(seconds / model.opt.timestep)):
        flap = a * w * math.cos(w * data.time)
        if lag_deg is None:
            data.ctrl[:] = [flap, flap]
        else:
            bend = a * w * math.cos(w * data.time - math.radians(lag_deg))
            data.ctrl[:] = [flap, bend, flap, bend]
        mujoco.mj_step(model, data)
    return float(data.qpos[0])


def main() -> None:
    for name, water in (("paper", WaterConfig()), ("physical", WaterConfig(**PHYSICAL))):
        active = RayDesign(bend="active")
        model = build_world(EpisodeSettings(creature=active, water=water), brain=False).model
        for f, amp, lag in CASES:
            print(f"{name:8s} active: {f} Hz, +-{amp} deg, bend {lag} deg behind: "
                  f"{travel(model, f, amp, lag):.2f} m in 8 s")
        for bend_hz in BEND_FREQUENCIES:
            ray = RayDesign(bend="passive", bend_frequency=bend_hz)
            model = build_world(EpisodeSettings(creature=ray, water=water), brain=False).model
            print(f"{name:8s} passive, rear parts at {bend_hz:4.1f} Hz (k = "
                  f"{ray.bend_stiffness:6.2f} N m/rad): flaps 2 Hz, +-38 deg: "
                  f"{travel(model, 2, 38, None):.2f} m in 8 s")


if __name__ == "__main__":
    main()
