"""aquaevo: artificial creatures that learn to swim in a virtual underwater environment.

Importing the package registers the MuJoCo engine plugin ``aquaevo.water`` (buoyancy and quadratic
drag, see :mod:`aquaevo.water`) so that any MJCF model can use it.
"""

import os

# MuJoCo picks its OpenGL backend when it is first imported: without a display, make that headless
# EGL (Mesa's software EGL works on machines with no GPU), unless the user chose one
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from aquaevo._native import __version__, load_plugins, plugin_library_path  # noqa: E402

load_plugins()

__all__ = ["__version__", "load_plugins", "plugin_library_path"]


def _register_gymnasium() -> None:
    """The Gymnasium ids (aquaevo/Flatfish-v0, ...; aquaevo.gym), when gymnasium is installed
    (``import aquaevo`` does not need it)."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None:
        return
    try:
        from aquaevo.gym import register
    except ImportError:  # a broken gymnasium must not break aquaevo
        return
    register()


_register_gymnasium()
