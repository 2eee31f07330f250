"""The Gymnasium ids and their registration by entry-point string: registering imports gymnasium
only, not the environments (``aquaevo.gym.envs`` is imported when an id is made)."""

from __future__ import annotations

IDS = {"aquaevo/Flatfish-v0": "flatfish", "aquaevo/Eel-v0": "eel", "aquaevo/Fish-v0": "fish",
       "aquaevo/Shark-v0": "shark", "aquaevo/Ray-v0": "ray", "aquaevo/Phototaxis-v0": "shark"}
PHOTOTAXIS = "aquaevo/Phototaxis-v0"  # a light drawn at every reset (task's light distribution)


def register() -> None:
    """Register the ids (idempotent); called by ``import aquaevo`` when gymnasium imports."""
    import gymnasium

    for env_id, creature in IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id, entry_point="aquaevo.gym.envs:AquaevoEnv",
            vector_entry_point="aquaevo.gym.envs:AquaevoVectorEnv",
            max_episode_steps=None,
            kwargs={"creature": creature, **({"phototaxis": True} if env_id == PHOTOTAXIS
                                             else {})})
