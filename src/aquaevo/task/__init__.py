"""The task: the world (bottom, light), the episode's settings, and the fitness of eq. (4);
``lights``: where the light is (the training lights of a run, their distribution).

Imports the parts below it (water, brain, creature, physics); never the evaluation or anything
above.
"""

from aquaevo.task.world import EpisodeSettings, TaskSettings, World, build_world

__all__ = ["EpisodeSettings", "TaskSettings", "World", "build_world"]
