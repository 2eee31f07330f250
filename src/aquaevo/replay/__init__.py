"""Seeing the swimming: a self-contained offline replay page and an MP4 of an episode."""

from aquaevo.replay.page import replay_data, write_replay_html
from aquaevo.replay.video import render_frames, write_video

__all__ = ["render_frames", "replay_data", "write_replay_html", "write_video"]
