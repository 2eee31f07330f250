"""aquaevo: artificial creatures that learn to swim in a virtual underwater environment.

Importing the package registers the MuJoCo engine plugin ``aquaevo.water`` (buoyancy and quadratic
drag, see :mod:`aquaevo.water`) so that any MJCF model can use it.
"""

from aquaevo._native import load_plugins, plugin_library_path

__version__ = "0.1.0"

load_plugins()

__all__ = ["__version__", "load_plugins", "plugin_library_path"]
