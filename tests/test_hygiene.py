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
