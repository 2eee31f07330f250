"""The errors of a run, for the user: one line, no traceback."""


class RunError(Exception):
    """A problem with a run directory or its files, for the user (no traceback)."""


class ClusterLost(RunError):
    """The Ray cluster went away mid-run (the checkpoint is intact: --resume continues)."""
