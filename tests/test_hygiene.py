"""The repository's own hygiene: small hand-written files, nothing MuJoCo writes gets committed."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 600
VENDORED = ("src/aquaevo/tools/replay/vendor/",)


def test_no_hand_written_source_file_is_over_600_lines():
    files = [p for p in (ROOT / "src").rglob("*")
             if p.suffix in (".py", ".c", ".h", ".html", ".js") and p.is_file()
             and not str(p.relative_to(ROOT)).startswith(VENDORED)]
    assert files
    long = {str(p.relative_to(ROOT)): n for p in files
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"over {MAX_LINES} lines: {long}"


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="not a git checkout")
def test_mujoco_log_is_neither_committed_nor_shown_as_new():
    tracked = subprocess.run(["git", "ls-files", "MUJOCO_LOG.TXT"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout
    assert tracked == ""
    ignored = subprocess.run(["git", "check-ignore", "-q", "MUJOCO_LOG.TXT"], cwd=ROOT)
    assert ignored.returncode == 0


def _sources():
    return [p for p in (ROOT / "src").rglob("*") if p.suffix in (".py", ".c", ".h")
            and p.is_file() and not str(p.relative_to(ROOT)).startswith(VENDORED)]


def test_source_comments_say_what_is_not_how_it_came_to_be():
    """No development stages, dates, machines or trials in src/: they belong in CHANGELOG.md
    and studies/."""
    import re

    history = re.compile(r"round[- ][0-9]|\b20[0-9]{2}-[0-9]{2}-[0-9]{2}\b|we tried|was tried|"
                         r"2-core machine|development machine|NOTES-mujoco|earlier default|"
                         r"the first study|\bprobe run\b", re.IGNORECASE)
    found = [f"{p.relative_to(ROOT)}:{n}: {line.strip()}" for p in _sources()
             for n, line in enumerate(p.read_text().splitlines(), 1) if history.search(line)]
    assert not found, "\n".join(found)


def test_every_docs_or_studies_path_that_the_source_cites_exists():
    import re

    cited = re.compile(r"\b((?:docs|studies|examples)/[A-Za-z0-9_./-]*[A-Za-z0-9_/])")
    missing = [f"{p.relative_to(ROOT)}: {m}" for p in _sources()
               for m in cited.findall(p.read_text())
               if not (ROOT / m).exists() and "*" not in m]
    assert not missing, "\n".join(missing)


def test_the_package_version_follows_the_changelog():
    import re
    import tomllib

    from aquaevo._native import __version__

    released = re.findall(r"^## \[(\d+\.\d+\.\d+)\] - \d{4}-\d{2}-\d{2}$",
                          (ROOT / "CHANGELOG.md").read_text(), re.MULTILINE)
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert released and released[0] == __version__ == project
