"""The measured timestep limits of the explicit drag, and the physics settings that expose them."""

import mujoco
import pytest

from aquaevo.physics import PhysicsSettings
from aquaevo.water.stability import PlateCase, is_stable, largest_stable_timestep


def test_stability_limit_brackets_the_linearised_bound():
    """A 2 cm plate at 3 m/s: bound 2T/(C_D v) = 1/112 s; stable at 1/120 s, not at 1/60 s."""
    case = PlateCase(thickness=0.02, speed=3.0, spin=12.0)
    assert not is_stable(case, 1 / 60, "euler")
    assert is_stable(case, 1 / 120, "euler")
    assert largest_stable_timestep(case, "implicitfast") == pytest.approx(1 / 120)


def test_default_physics_step_is_stable_for_a_thin_fast_fin():
    case = PlateCase(thickness=0.01, speed=3.0, spin=12.0)
    settings = PhysicsSettings()
    assert is_stable(case, settings.timestep, settings.integrator)


def test_physics_settings():
    default = PhysicsSettings()
    assert default.timestep == pytest.approx(1 / 120) and default.integrator == "rk4"
    s = PhysicsSettings(substeps=4, integrator="implicitfast")
    assert s.timestep == pytest.approx(1 / 240)
    spec = mujoco.MjSpec()
    s.apply(spec)
    model = spec.compile()
    assert model.opt.timestep == pytest.approx(1 / 240)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for bad, message in [({"substeps": 0}, "physics.substeps must be an integer in 1..1,000,000"),
                         ({"substeps": 1_000_001}, "physics.substeps must be an integer in 1"),
                         ({"substeps": 2.5}, "physics.substeps"),
                         ({"integrator": "verlet"}, "physics.integrator must be one of"),
                         ({"control_dt": 0}, "physics.control_dt")]:
        with pytest.raises(ValueError, match=message):
            PhysicsSettings(**bad)
