"""aquaevo: artificial creatures that learn to swim in a virtual underwater environment.

Importing the package registers the MuJoCo engine plugins ``aquaevo.water`` (buoyancy and
quadratic drag, see :mod:`aquaevo.water`) and ``aquaevo.brain``, so that any MJCF model can use
them, and, when gymnasium is installed, the Gymnasium ids (``aquaevo/Flatfish-v0``, ...). It
stays light: the API's modules, Gymnasium's environments, Ray, matplotlib and pyribs are
imported when first used.

The Python API (:mod:`aquaevo.api`): ``evolve(config=None, *, out, **overrides) -> Run``,
``load_run(dir) -> Run`` and ``Run``.
"""

import os

# MuJoCo picks its OpenGL backend when it is first imported: without a display, make that headless
# EGL (Mesa's software EGL works on machines with no GPU), unless the user chose one
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from aquaevo._native import __version__, load_plugins, plugin_library_path  # noqa: E402

load_plugins()

_API = ("Replay", "Run", "evolve", "load_run")
__all__ = ["Replay", "Run", "__version__", "evolve", "load_plugins", "load_run",
           "plugin_library_path"]


def __getattr__(name: str):
    if name in _API:
        from aquaevo import api

        return getattr(api, name)
    raise AttributeError(f"module 'aquaevo' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))


def _register_gymnasium() -> None:
    """The Gymnasium ids, when gymnasium is installed (``import aquaevo`` does not need it)."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None:
        return
    try:
        from aquaevo.gym.ids import register
    except ImportError:  # a broken gymnasium must not break aquaevo
        return
    try:
        register()
    except ImportError:
        return


_register_gymnasium()
