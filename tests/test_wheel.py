"""The package builds as a wheel that installs and works outside the repository."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_installs_and_validates_outside_the_repository(tmp_path):
    if shutil.which("cc") is None and shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--no-build-isolation", "-w", str(wheels), str(ROOT)], check=True,
                   cwd=tmp_path)
    (wheel,) = wheels.glob("aquaevo-*.whl")
    venv = tmp_path / "venv"
    # the new environment sees this one's installed dependencies (mujoco, numpy) but not the
    # repository's editable aquaevo: the wheel is installed into its own site-packages
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = subprocess.run([sys.executable, "-c", "import mujoco, os; "
                           "print(os.path.dirname(os.path.dirname(mujoco.__file__)))"],
                          check=True, capture_output=True, text=True).stdout.strip()
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    subprocess.run([py, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", str(wheel)],
                   check=True, env=env)
    pth = next((venv / "lib").glob("python*/site-packages"))
    (pth / "deps.pth").write_text(site + "\n")
    out = subprocess.run([py, "-c", "import aquaevo, sys; print(aquaevo.__file__); "
                          "from aquaevo.cli import main; sys.exit(main(['validate', '--json']))"],
                         capture_output=True, text=True, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    assert str(venv) in out.stdout.splitlines()[0]
    assert '"passed": true' in out.stdout
