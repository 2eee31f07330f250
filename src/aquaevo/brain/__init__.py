"""The creature's brain: the paper's 3-layer network driving phase oscillators (plugin
``aquaevo.brain``), its genome layout and its NumPy twin."""

from aquaevo.brain.config import PLUGIN_NAME, BrainConfig, GenomeLayout
from aquaevo.brain.reference import control_step_reference, network_inputs_reference

__all__ = [
    "PLUGIN_NAME",
    "BrainConfig",
    "GenomeLayout",
    "control_step_reference",
    "network_inputs_reference",
]
