"""Optimizers: they see only flat float64 vectors and fitness values (ask/tell), never MuJoCo.

One module per optimizer (``ga``, ``cmaes``, ``ng``) behind ``base``'s interface; ``factory``
builds the run's by ``[optimizer] kind`` from its own settings and owns the initial distribution
of genomes. A part: imports nothing else of aquaevo (no creature, task or water), so that
every optimizer is tested on plain functions.
"""

from aquaevo.optim.ga import GA, GASettings, blx_alpha, gaussian_mutation

__all__ = ["GA", "GASettings", "blx_alpha", "gaussian_mutation"]
