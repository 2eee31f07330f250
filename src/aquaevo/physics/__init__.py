"""Physics settings shared by every simulation: the control step, its physics substeps, the
integrator (``[physics]``).

Below the water and the creatures (the water's stability study reads the integrator); imports
nothing of aquaevo but the build (``aquaevo._native``).
"""

from aquaevo.physics.settings import INTEGRATORS, PhysicsSettings, integrator_enum

__all__ = ["INTEGRATORS", "PhysicsSettings", "integrator_enum"]
