"""Cancelling stops the worker processes too: SIGTERM to a parallel generation leaves none behind,
and what finished is kept for the resume."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.timeout(180)


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:  # field 4 of /proc/<pid>/stat: the parent's pid
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_sigterm_to_a_parallel_generation_stops_its_workers(tmp_path):
    env = {**os.environ, "REWARDLESS_DATA": str(tmp_path / "data"), "MUJOCO_GL": "egl"}
    parent = subprocess.Popen(
        [sys.executable, "-m", "benchmark.cli", "datasets", "generate",
         "doordrawer/multitask-tiny-v1", "--workers", "2"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2:  # the spawned pool is up
            workers = [c for c in _children(parent.pid) if _alive(c)]
            time.sleep(0.2)
        assert workers, "the generation never started its workers"
        time.sleep(1.0)
        parent.send_signal(signal.SIGTERM)
        parent.wait(timeout=60)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.2)
        assert not [w for w in workers if _alive(w)], "workers outlived their parent"
        assert parent.returncode != 0
    finally:
        if parent.poll() is None:
            parent.kill()
        for w in _children(parent.pid):
            os.kill(w, signal.SIGKILL)


_POOL_SCRIPT = """
import sys, time
from benchmark.processes import worker_pool

def work(s):
    time.sleep(s)
    return s

if __name__ == "__main__":
    with worker_pool(2) as pool:
        futures = [pool.submit(work, 60) for _ in range(4)]
        print("started", flush=True)
        for f in futures:
            f.result()
"""


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_pool_terminates_workers_busy_with_long_tasks(tmp_path, sig):
    script = tmp_path / "pool.py"
    script.write_text(_POOL_SCRIPT)
    # A shell's background job (`pytest ... &`) starts with SIGINT ignored, and an ignored
    # signal stays ignored across exec: give the child the default handling a terminal gives.
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert parent.stdout.readline().strip() == "started"
        deadline = time.monotonic() + 30
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2:
            workers = [c for c in _children(parent.pid) if _alive(c)]
            time.sleep(0.1)
        time.sleep(0.5)  # both workers are inside their 60 s task now
        parent.send_signal(sig)
        parent.wait(timeout=20)
        time.sleep(1.0)
        assert workers and not [w for w in workers if _alive(w)]  # not after 60 s: now
    finally:
        if parent.poll() is None:
            parent.kill()
        for w in _children(parent.pid):
            os.kill(w, signal.SIGKILL)
