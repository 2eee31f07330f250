"""The experiment: ``settings`` (every run setting, one frozen tree, TOML), ``run`` (the
generation loop, crash-safe and resumable), ``rundir`` (the files of a run directory, the history,
loading genomes), ``checkpoint``, ``progress`` (the bar), ``errors`` and ``sweep`` (many runs).

Imports the measures, the evaluation, the task and the parts below them; never the Gymnasium
environments, the tools or the CLI.
"""
