"""Finding and registering aquaevo's compiled MuJoCo plugins."""

from __future__ import annotations

import functools
from pathlib import Path

import mujoco

_PACKAGE_DIR = Path(__file__).resolve().parent


def plugin_library_path() -> Path:
    """Path of the compiled ``aquaevo.water`` plugin library (built by the package's own build)."""
    found = sorted((_PACKAGE_DIR / "water").glob("_plugin*.so"))
    if not found:
        raise ImportError(
            f"aquaevo's native plugin is not built: no _plugin*.so in {_PACKAGE_DIR / 'water'}. "
            "Install the package with pip (pip install . or pip install -e .), or run `make setup`."
        )
    return found[0]


@functools.cache
def load_plugins() -> Path:
    """Register the ``aquaevo.water`` plugin with MuJoCo (idempotent); returns the library path."""
    path = plugin_library_path()
    mujoco.mj_loadPluginLibrary(str(path))
    return path
