"""Every `make bench` script runs (issue 45): each for seconds, on the data a test machine has.

Benchmarks never fail on a number, so without this a script can rot unseen (bench_render.py
imported a name its module no longer exported). The numbers of these quick runs mean nothing;
the test asks only that each script exits 0 and that what it writes is JSON.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "perf"))
import run_all  # noqa: E402

NAMES = [name for name, _ in run_all.BENCHES]


def test_every_benchmark_has_a_quick_form():
    assert set(run_all.QUICK) == set(NAMES)
    for name in NAMES:
        script = Path(run_all.command(name)[0])
        assert script.is_file(), f"{name}: {script} is missing"


@pytest.mark.parametrize("name", NAMES)
def test_the_benchmark_runs(name, tmp_path, toy_dataset):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    done = subprocess.run([sys.executable, *run_all.command(name, tmp_path)], env=env,
                          capture_output=True, text=True, timeout=240, cwd=tmp_path)
    assert done.returncode == 0, f"{name} exited {done.returncode}:\n{done.stderr[-3000:]}"
    for written in tmp_path.glob("*.json"):
        json.loads(written.read_text())  # complete JSON, not a torn write


def test_an_unknown_benchmark_is_refused_with_the_known_names():
    done = subprocess.run([sys.executable, str(ROOT / "perf" / "run_all.py"), "nope"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "unknown: nope" in done.stderr and "cql-cpu" in done.stderr
