"""Commands over a run and its parts: ``validate`` (closed-form physics checks) with ``gait``
(the creature checks), ``bench`` (throughput ratios), ``report`` (the paper's figures) and
``replay/`` (a 3-D web page and a video of an elite).

Read runs, never write them; may import everything below (the experiment, measures, evaluation,
task and parts), and only the CLI imports them.
"""
