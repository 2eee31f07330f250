"""The build: aquaevo's version, its compiled MuJoCo plugins (found and registered), the
functions they export (the water's per-body wrenches) and the fingerprint of the code that
computes.

The bottom of the package: it imports nothing of aquaevo, and everything may import it."""

from __future__ import annotations

import contextlib
import ctypes
import functools
import threading
from pathlib import Path

import mujoco
import numpy as np

_PACKAGE_DIR = Path(__file__).resolve().parent


__version__ = "0.5.0"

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
def _water_wrenches_function():
    """The water library's exported ``aq_water_wrenches`` (wrench.c), with its C signature."""
    load_plugins()  # (the same file, so ctypes gets the library MuJoCo already holds)
    fn = ctypes.CDLL(str(plugin_library_path("water"))).aq_water_wrenches
    fn.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
    fn.restype = ctypes.c_int
    return fn


def plugin_wrenches(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Each body's water wrench, (nbody, 6): force (N) and torque (N m) about the body's centre of
    mass ``data.xipos``, world frame, as the ``aquaevo.water`` plugin applies them at ``data``'s
    state (its own C code; the added mass's forces apart), summed over its instances; zeros where
    the model has none. ``data`` must hold positions and velocities (mj_forward); nothing in it is
    written. The NumPy twin is ``aquaevo.water.reference_wrenches``."""
    out = np.zeros((model.nbody, 6))
    _water_wrenches_function()(model._address, data._address, out.ctypes.data)
    return out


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


_TIMERS = {"lock": threading.Lock(), "depth": 0, "saved": None}


@functools.cache
def _mjcb_time() -> ctypes.c_void_p | None:
    """MuJoCo's global ``mjcb_time`` (the clock of its stage timers), or None where it cannot
    be reached (another platform's library name)."""
    try:
        lib = ctypes.CDLL(str(Path(mujoco.__file__).parent / f"libmujoco.so.{mujoco.__version__}"))
        return ctypes.c_void_p.in_dll(lib, "mjcb_time")
    except (OSError, ValueError):
        return None


@contextlib.contextmanager
def engine_timers_off():
    """MuJoCo's stage timers (``mjData.timer``) off inside the block, then as they were.

    mujoco 4.0.1 sets ``mjcb_time`` to a steady clock, which every stage of every step reads
    twice: 14 % of the flatfish's closed-loop step, 30 % of a bare model's (studies/cost/). The
    timers only record durations, so switching them off changes no result; the evaluation does
    it while it steps (nested blocks and threads share one switch)."""
    ptr = _mjcb_time()
    if ptr is None:
        yield
        return
    with _TIMERS["lock"]:
        if _TIMERS["depth"] == 0:
            _TIMERS["saved"] = ptr.value
            ptr.value = None
        _TIMERS["depth"] += 1
    try:
        yield
    finally:
        with _TIMERS["lock"]:
            _TIMERS["depth"] -= 1
            if _TIMERS["depth"] == 0:
                ptr.value = _TIMERS["saved"]
