"""How large a timestep the explicit quadratic drag tolerates on thin, light plates.

A plate of the water's density, thickness T, moving face-on at v decays at the linearised rate
lambda = C_D v / T (1/s); an explicit step of dt > 1/lambda overshoots (the velocity reverses within
one step) and dt > 2/lambda makes energy grow. Thin plates moving fast are the stiff case, which is
what a swimming creature's fins are. This module measures the limit through MuJoCo itself: a
neutral plate released with a face-on speed and a flapping spin must lose kinetic energy at every
step and end where a 16x finer timestep ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from aquaevo.physics import integrator_enum
from aquaevo.water.config import WaterConfig
from aquaevo.water.mjcf import add_water

# candidate physics timesteps: 1/60 s divided by these
DIVISORS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)


@dataclass(frozen=True)
class PlateCase:
    length: float = 0.20  # m, along the swimming direction
    width: float = 0.20  # m, across the body
    thickness: float = 0.02  # m, full thickness
    speed: float = 3.0  # m/s, initial face-on speed
    spin: float = 12.0  # rad/s, initial flapping spin about the plate's across axis


def plate_model(case: PlateCase, timestep: float, integrator: str, water: WaterConfig):
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, -9.80665, 0.0]
    spec.option.timestep = timestep
    spec.option.integrator = integrator_enum(integrator)
    spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    add_water(spec, water)
    body = spec.worldbody.add_body(pos=[0, 5, 0])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, density=water.density,
                  size=[case.length / 2, case.thickness / 2, case.width / 2])
    return spec.compile()


def release(case: PlateCase, timestep: float, integrator: str, water: WaterConfig,
            seconds: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic energies (J) at every step and the final qpos of a released plate."""
    model = plate_model(case, timestep, integrator, water)
    data = mujoco.MjData(model)
    data.qvel[1] = case.speed  # up, face-on (the plate lies flat, y is up)
    data.qvel[5] = case.spin  # about the plate's local z: flapping
    nstep = round(seconds / timestep)
    energy = np.empty(nstep + 1)
    mujoco.mj_forward(model, data)
    energy[0] = data.energy[1]
    for i in range(nstep):
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        energy[i + 1] = data.energy[1]
        if not np.isfinite(energy[i + 1]) or energy[i + 1] > 1e3 * energy[0]:
            energy[i + 1 :] = np.inf
            break
    return energy, data.qpos.copy()


def is_stable(case: PlateCase, timestep: float, integrator: str,
              water: WaterConfig | None = None) -> bool:
    """Finite, and the kinetic energy never grows from one step to the next (drag only takes)."""
    energy, _ = release(case, timestep, integrator, water or WaterConfig())
    return bool(np.all(np.isfinite(energy)) and np.all(np.diff(energy) <= 1e-12 * energy[0]))


def position_error(case: PlateCase, timestep: float, integrator: str,
                   water: WaterConfig | None = None) -> float:
    """Distance after 1 s from a run at 1/30720 s with RK4, over the distance travelled."""
    water = water or WaterConfig()
    _, qpos = release(case, timestep, integrator, water)
    _, fine = release(case, 1.0 / 60.0 / 512, "rk4", water)
    start = np.array([0.0, 5.0, 0.0])
    return float(np.linalg.norm(qpos[:3] - fine[:3]) / np.linalg.norm(fine[:3] - start))


def largest_stable_timestep(case: PlateCase, integrator: str,
                            water: WaterConfig | None = None) -> float | None:
    """The largest 1/60/k (k in DIVISORS) at which the plate is stable, and all finer ones are."""
    best = None
    for k in reversed(DIVISORS):
        if not is_stable(case, 1.0 / 60.0 / k, integrator, water):
            break
        best = 1.0 / 60.0 / k
    return best
