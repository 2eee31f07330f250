"""Measures of recorded episodes: ``analysis`` (``aquaevo analyze``), ``swimming`` (Strouhal
number, slip, cost of transport), ``phototaxis`` (held-out lights, steering), ``signals``
(dominant frequency, travelling wave) and ``convergence`` (the dt/2 and dt/4 criterion every
evolved result states).

Imports the evaluation (it re-simulates), the task and the parts below them; never the experiment,
the tools or the CLI.
"""
