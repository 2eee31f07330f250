"""Physics settings shared by every simulation: the control step, its physics substeps, the
integrator.

The paper steps its world at 1/60 s. Quadratic drag is explicit in MuJoCo (its implicit integrators
do not differentiate plugin forces), and on thin, light plates one step of 1/60 s is unstable: see
``docs/explanation/timestep.md`` for the measured limits. A control step is therefore split into
``substeps`` physics steps of ``control_dt / substeps``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco

INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")


MAX_SUBSTEPS = 1_000_000  # the brain plugin's limit (its config key substeps)


@dataclass(frozen=True)
class PhysicsSettings:
    control_dt: float = field(default=1.0 / 60.0, metadata={
        "unit": "s", "valid": "in (0, 1)",
        "doc": "one step of the paper: one controller update"})
    substeps: int = field(default=2, metadata={
        "unit": "-", "valid": f"1 to {MAX_SUBSTEPS:,}",
        "doc": "physics steps per control step (2: dt = 1/120 s); a creature with its own "
               "substeps overrides it"})
    integrator: str = field(default="rk4", metadata={
        "unit": "-", "valid": '"euler", "implicitfast", "implicit" or "rk4"',
        "doc": "MuJoCo's integrator"})

    def __post_init__(self) -> None:
        if isinstance(self.control_dt, bool) or not isinstance(self.control_dt, int | float) or \
                not 0 < self.control_dt < 1:
            raise ValueError(f"physics.control_dt must be a number of seconds in (0, 1), got "
                             f"{self.control_dt!r}")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int) or \
                not 1 <= self.substeps <= MAX_SUBSTEPS:
            raise ValueError(f"physics.substeps must be an integer in 1..{MAX_SUBSTEPS:,}, got "
                             f"{self.substeps!r}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"physics.integrator must be one of {', '.join(INTEGRATORS)}, got "
                             f"{self.integrator!r}")

    @property
    def timestep(self) -> float:
        """The physics timestep (s)."""
        return self.control_dt / self.substeps

    def apply(self, spec: mujoco.MjSpec | mujoco.MjModel) -> None:
        """Set the timestep and integrator of a spec or a compiled model (in place)."""
        option = spec.option if isinstance(spec, mujoco.MjSpec) else spec.opt
        option.timestep = self.timestep
        option.integrator = integrator_enum(self.integrator)


def integrator_enum(name: str) -> mujoco.mjtIntegrator:
    return {
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    }[name]
