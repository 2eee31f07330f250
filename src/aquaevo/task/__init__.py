"""The task: the world (bottom, light), the episode's settings, and the fitness of eq. (4)."""

from aquaevo.task.world import EpisodeSettings, TaskSettings, World, build_world

__all__ = ["EpisodeSettings", "TaskSettings", "World", "build_world"]
