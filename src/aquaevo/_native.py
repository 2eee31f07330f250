"""The build: aquaevo's version, its compiled MuJoCo plugins (found and registered) and the
fingerprint of the code that computes.

The bottom of the package: it imports nothing of aquaevo, and everything may import it."""

from __future__ import annotations

import functools
from pathlib import Path

import mujoco

_PACKAGE_DIR = Path(__file__).resolve().parent


__version__ = "0.1.0"

PLUGINS = ("water", "brain")  # aquaevo.water, aquaevo.brain


def plugin_library_path(name: str = "water") -> Path:
    """Path of the compiled ``aquaevo.<name>`` plugin library (built by the package's build)."""
    found = sorted((_PACKAGE_DIR / name).glob("_plugin*.so"))
    if not found:
        raise ImportError(
            f"aquaevo's native plugin is not built: no _plugin*.so in {_PACKAGE_DIR / name}. "
            "Install the package with pip (pip install . or pip install -e .), or run `make setup`."
        )
    return found[0]


@functools.cache
def load_plugins() -> tuple[Path, ...]:
    """Register aquaevo's MuJoCo plugins (idempotent); returns the library paths."""
    paths = tuple(plugin_library_path(name) for name in PLUGINS)
    for path in paths:
        mujoco.mj_loadPluginLibrary(str(path))
    return paths


@functools.cache
def build_fingerprint() -> str:
    """What must be equal for two processes to compute the same bits: the SHA-256 of the native
    plugins' libraries and of the package's Python files, with the mujoco and aquaevo versions
    (a Ray actor of another build is refused)."""
    import hashlib

    h = hashlib.sha256()
    for path in (plugin_library_path(name) for name in PLUGINS):
        h.update(path.read_bytes())
    py = hashlib.sha256()
    for path in sorted(_PACKAGE_DIR.rglob("*.py")):
        py.update(path.relative_to(_PACKAGE_DIR).as_posix().encode() + b"\0" + path.read_bytes())
    return (f"aquaevo {__version__}, mujoco {mujoco.__version__}, plugins {h.hexdigest()[:16]}, "
            f"python {py.hexdigest()[:16]}")
