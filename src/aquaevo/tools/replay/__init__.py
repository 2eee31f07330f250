"""Seeing the swimming: a self-contained offline replay page and an MP4 of an episode.

Imports a recording (``aquaevo.evaluate``) and the world (``aquaevo.task``); the report uses it.
"""

from aquaevo.tools.replay.page import replay_data, write_replay_html
from aquaevo.tools.replay.video import render_frames, write_video

__all__ = ["render_frames", "replay_data", "write_replay_html", "write_video"]
