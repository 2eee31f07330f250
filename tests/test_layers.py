"""The house in layers: each package imports only from those below it, no import circles between
packages or between the modules of one package (import-linter's contracts in pyproject.toml), at
most three modules at the top, every package says what it is for and what it may import."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "aquaevo"
LINT = Path(sys.executable).with_name("lint-imports")


def lint(src: Path, config: Path) -> subprocess.CompletedProcess:
    """import-linter's contracts of ``config`` over the package ``aquaevo`` found in ``src``."""
    return subprocess.run([str(LINT), "--config", str(config), "--no-cache"], cwd=src,
                          capture_output=True, text=True, env={"PYTHONPATH": str(src)})


def test_the_package_keeps_its_layers_and_has_no_import_circles():
    out = lint(PACKAGE.parent, ROOT / "pyproject.toml")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "2 kept, 0 broken" in out.stdout, out.stdout


def _copy(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src / "aquaevo", ignore=shutil.ignore_patterns("*.so", "__pycache__",
                                                                            "vendor"))
    return src


@pytest.mark.parametrize("module, line, broken", [
    # the water reaching up to the experiment: a layer imports from one above it
    ("water/config.py", "from aquaevo.experiment.settings import Settings", "stacked BROKEN"),
    # two parts that must stay independent
    ("optim/base.py", "import aquaevo.creature.base", "stacked BROKEN"),
    # a circle inside a package: signals would import the analysis that imports it
    ("measure/signals.py", "from aquaevo.measure.analysis import analyze", "any package BROKEN"),
    # a circle through a function-level import
    ("experiment/checkpoint.py", "def f():\n    from aquaevo.experiment.run import evolve",
     "any package BROKEN"),
])
def test_an_import_from_above_or_a_circle_fails_the_contracts(tmp_path, module, line, broken):
    src = _copy(tmp_path)
    path = src / "aquaevo" / module
    path.write_text(path.read_text() + "\n" + line + "\n")
    out = lint(src, ROOT / "pyproject.toml")
    assert out.returncode != 0, out.stdout
    assert broken in out.stdout, out.stdout


def _imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            out.add(node.module or "")
    return out


def test_no_module_imports_the_package_root():
    """``import aquaevo`` runs the root's __init__, which registers the Gymnasium ids and so
    imports nearly everything: from inside the package that is an import from above."""
    offenders = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
                 if p.name != "__init__.py" or p.parent != PACKAGE
                 if "aquaevo" in _imports(p)]
    assert offenders == []


def test_four_modules_at_the_top_and_every_package_says_its_role():
    """The top holds the package, the build, the Python API and the CLI; the rest is in
    packages by role."""
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert top == ["__init__.py", "_native.py", "api.py", "cli.py"]
    packages = [p for p in PACKAGE.rglob("__init__.py") if "vendor" not in p.parts]
    assert len(packages) >= 12
    for init in packages:
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert len(doc.splitlines()) >= 2, f"{init.relative_to(PACKAGE)} has no docstring"
        if init.parent != PACKAGE and init.parent.parent == PACKAGE:
            assert "import" in doc.lower(), (f"{init.relative_to(PACKAGE)}'s docstring does not "
                                             "say what it may import")


def test_the_import_graph_has_no_circles_read_from_the_source():
    """The project's own reading of the graph (benchmarks/import_graph.py, which also counts
    benchmarks/ and function-level imports) agrees: no circle."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import import_graph
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    assert import_graph.circles(import_graph.graph()) == []
    assert import_graph.circles(import_graph.graph(per_module=True)) == []
