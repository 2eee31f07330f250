"""Optimizers: they see only flat float64 vectors and fitness values (ask/tell), never MuJoCo."""

from aquaevo.optim.ga import GA, GASettings, blx_alpha, gaussian_mutation

__all__ = ["GA", "GASettings", "blx_alpha", "gaussian_mutation"]
