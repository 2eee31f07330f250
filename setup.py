"""Build of aquaevo's native part: MuJoCo engine plugins compiled against the pinned mujoco wheel.

The wheel ships its headers and libmujoco; the library is linked to that exact file, with an rpath
to the installed mujoco package beside aquaevo ($ORIGIN/../../mujoco from aquaevo/water/). The
shared object has no Python module init: `import aquaevo` hands it to mj_loadPluginLibrary.
"""

from pathlib import Path

import mujoco
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

MUJOCO_DIR = Path(mujoco.__file__).resolve().parent
LIBMUJOCO = MUJOCO_DIR / f"libmujoco.so.{mujoco.__version__}"


class build_plugin(build_ext):
    """Plain shared libraries: no PyInit symbol is exported or required."""

    def get_export_symbols(self, ext):
        return []



def plugin(name: str) -> Extension:
    return Extension(
        f"aquaevo.{name}._plugin",
        sources=sorted(str(c) for c in Path(f"src/aquaevo/{name}").glob("*.c")),
        depends=sorted(str(h) for h in Path(f"src/aquaevo/{name}").glob("*.h")),
        include_dirs=[str(MUJOCO_DIR / "include")],
        # IEEE arithmetic as written (no -ffast-math: results must equal the NumPy twins and be
        # reproducible); -fexceptions so that mju_error, which the Python bindings turn into a C++
        # exception, can unwind through our frames.
        extra_compile_args=["-O3", "-std=c11", "-fexceptions", "-fno-fast-math", "-ffp-contract=off",
                            "-fno-math-errno",
                            "-Wall", "-Wextra", "-Wno-unused-parameter"],
        extra_link_args=[str(LIBMUJOCO), "-Wl,-rpath,$ORIGIN/../../mujoco"],
    )


setup(ext_modules=[plugin("water"), plugin("brain")], cmdclass={"build_ext": build_plugin})
