"""The water: buoyancy and quadratic drag for MuJoCo rigid bodies (plugin ``aquaevo.water``).

- :class:`WaterConfig`: the plugin's settings (its config keys), validated.
- :func:`add_water`, :func:`add_water_to_xml`: put the water into an ``MjSpec`` or an MJCF string.
- :func:`plugin_wrenches`: each body's wrench as the plugin applies it at a state (its C code);
  :func:`reference_wrenches`: the NumPy twin of the plugin's equations.
- ``checks`` (closed-form answers of ``aquaevo validate``), ``stability`` (the timestep limits of
  thin plates).

A part, usable on its own in any MJCF: imports only the physics settings and the build
(``aquaevo.physics``, ``aquaevo._native``), never the creatures, the task or evolution.
"""

from aquaevo._native import plugin_wrenches
from aquaevo.water.config import PLUGIN_NAME, WaterConfig
from aquaevo.water.mjcf import add_water, add_water_to_xml
from aquaevo.water.reference import reference_qfrc, reference_wrenches

__all__ = [
    "PLUGIN_NAME",
    "WaterConfig",
    "add_water",
    "add_water_to_xml",
    "plugin_wrenches",
    "reference_qfrc",
    "reference_wrenches",
]
