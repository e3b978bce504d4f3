"""Machine faults (issue 47): read-only and full outputs are said before work starts; a write
the machine refuses later is one plain line and exit 1, with no partial file left.

Faults injected: a results folder under /sys (read-only even for root), a disk reporting 1 MB
free (shutil.disk_usage), and a write that fails with ENOSPC halfway through the tables.
"""

import errno
import os
import shutil
import subprocess
import sys
from collections import namedtuple
from pathlib import Path

import pytest

from benchmark.cli import main
from benchmark.files import OutputError, check_output_dir

READ_ONLY = Path("/sys/rewardless-test-output")


def _read_only_here() -> bool:
    try:
        READ_ONLY.mkdir()
    except OSError:
        return True
    READ_ONLY.rmdir()
    return False


@pytest.mark.skipif(not _read_only_here(), reason="/sys is writable on this machine")
def test_a_read_only_results_folder_is_refused_before_any_run(tmp_path):
    t0 = __import__("time").monotonic()
    done = subprocess.run([sys.executable, "-m", "benchmark.cli", "run", "--profile", "smoke",
                           "--suite", "toy", "--methods", "bc", "--seeds", "0", "--results",
                           str(READ_ONLY)], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "REWARDLESS_RUNS": str(tmp_path / "runs")})
    assert done.returncode == 2
    text = " ".join(done.stderr.split())
    assert f"{READ_ONLY}: cannot write result files there" in text and "Traceback" not in text
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").rglob("*.pt"))
    assert __import__("time").monotonic() - t0 < 60


def test_a_full_disk_is_refused_before_work_naming_the_folder(tmp_path, monkeypatch):
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage(10**9, 10**9 - 10**6, 10**6))
    with pytest.raises(OutputError, match=r"1 MB free for result files, at least 268 MB"):
        check_output_dir(tmp_path / "results", "result files")


def test_a_write_refused_later_is_one_line_exit_1_and_leaves_nothing(tmp_path, monkeypatch,
                                                                      capsys):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp_path / "tables"))

    monkeypatch.setattr(os, "fsync", full)  # every atomic write fails at its flush
    code = main(["tables", "--profile", "smoke", "--results", str(tmp_path / "none"),
                 "--out", str(tmp_path / "tables")])
    err = capsys.readouterr()
    assert code == 1
    assert "No space left on device" in err.out + err.err and "Traceback" not in err.out + err.err
    assert not [p for p in (tmp_path / "tables").rglob("*") if p.is_file()]  # no partial file
