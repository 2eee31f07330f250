"""The Gymnasium environments of aquaevo's tasks (``aquaevo/Flatfish-v0``, ``Eel-v0``,
``Fish-v0``, ``Shark-v0``, ``Ray-v0``, ``Phototaxis-v0``), exact to the native evaluation;
registered by ``import aquaevo`` when gymnasium is installed (``ids``: by entry-point string, so
that the environments' module is imported only when an id is made).

Imports the experiment's settings (a run's TOML sections), the evaluation, the task and the parts
below them; nothing above (tools, the CLI).
"""

from aquaevo.gym.ids import IDS, PHOTOTAXIS, register

__all__ = ["IDS", "PHOTOTAXIS", "AquaevoEnv", "AquaevoVectorEnv", "register"]


def __getattr__(name: str):
    if name in ("AquaevoEnv", "AquaevoVectorEnv"):
        from aquaevo.gym import envs

        return getattr(envs, name)
    raise AttributeError(f"module 'aquaevo.gym' has no attribute {name!r}")
