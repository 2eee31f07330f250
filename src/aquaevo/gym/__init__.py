"""The Gymnasium environments of aquaevo's tasks (``aquaevo/Flatfish-v0``, ``Eel-v0``,
``Fish-v0``, ``Shark-v0``, ``Ray-v0``, ``Phototaxis-v0``), exact to the native evaluation;
registered by ``import aquaevo`` when gymnasium is installed.

Imports the experiment's settings (a run's TOML sections), the evaluation, the task and the parts
below them; nothing above (tools, the CLI).
"""

from aquaevo.gym.envs import IDS, PHOTOTAXIS, AquaevoEnv, AquaevoVectorEnv, register

__all__ = ["IDS", "PHOTOTAXIS", "AquaevoEnv", "AquaevoVectorEnv", "register"]
