"""What the repository itself may hold: code, specs, results and prose, never run state."""

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
BINARY_RUN_STATE = ("*.pt", "*.pth", "*.ckpt")


@pytest.mark.skipif(shutil.which("git") is None or not (REPO / ".git").exists(),
                    reason="not a git checkout")
def test_no_run_state_is_tracked():
    tracked = subprocess.run(["git", "ls-files", *BINARY_RUN_STATE], cwd=REPO, check=True,
                             capture_output=True, text=True).stdout.split()
    assert tracked == [], "checkpoints belong under runs/ (ignored), not in git (issue 44)"
    ignored = subprocess.run(["git", "check-ignore", "--no-index", "docs/x.pt", "a/b.ckpt"],
                             cwd=REPO, capture_output=True, text=True).stdout.split()
    assert ignored == ["docs/x.pt", "a/b.ckpt"]
