"""The creature's brain: the paper's 3-layer network driving phase oscillators (plugin
``aquaevo.brain``), its genome layout and its NumPy twin.

A part: imports nothing of aquaevo (it reads what a creature declares through the model, never the
creature's code).
"""

from aquaevo.brain.config import PLUGIN_NAME, BrainConfig, GenomeLayout
from aquaevo.brain.reference import control_step_reference, network_inputs_reference

__all__ = [
    "PLUGIN_NAME",
    "BrainConfig",
    "GenomeLayout",
    "control_step_reference",
    "network_inputs_reference",
]
