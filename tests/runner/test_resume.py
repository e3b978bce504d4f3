"""Kill a real run mid-way (SIGKILL), resume it, and get the uninterrupted run's result."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from benchmark.results import load_result
from benchmark.runner import checkpoints, plan
from benchmark.runner.loop import run

HERE = Path(__file__).parent
REPO = HERE.parent.parent


def _killed_mid_run(spec, results: Path, work: Path) -> Path:
    """Start `spec` in a CLI process, SIGKILL it once its first checkpoint exists."""
    ckpt = spec.result_path(work).with_suffix(".pt")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), str(REPO)]),
           "REWARDLESS_RUNS": str(work)}
    cmd = [sys.executable, "-m", "benchmark.runner.cli", "run", "--profile", "smoke",
           "--suite", "toy", "--methods", spec.target, "--seeds", str(spec.seed),
           "--threads", "1", "--results", str(results)]
    proc = subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not ckpt.exists():
            assert proc.poll() is None and time.monotonic() < deadline, "no checkpoint written"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    return ckpt


def test_killed_run_resumes_to_identical_result(tmp_path, timeless):
    (spec,) = plan("smoke", ["toy"], ["sleepy_method:make"], seeds=[0])
    results, work = tmp_path / "results", tmp_path / "work"
    ckpt = _killed_mid_run(spec, results, work)
    assert not spec.result_path(results).exists()
    step = checkpoints.load(ckpt)["step"]
    assert 0 < step < 40

    resumed = load_result(run(spec, results, work, threads=1))
    assert not ckpt.exists()
    fresh = load_result(run(spec, tmp_path / "fresh", tmp_path / "fresh_work", threads=1))
    assert timeless(resumed) == timeless(fresh)


def test_a_flipped_byte_in_a_checkpoint_is_caught_and_the_run_starts_over(
        tmp_path, capsys, timeless):
    (spec,) = plan("smoke", ["toy"], ["sleepy_method:make"], seeds=[0])
    results, work = tmp_path / "results", tmp_path / "work"
    ckpt = _killed_mid_run(spec, results, work)
    raw = bytearray(ckpt.read_bytes())
    raw[len(raw) // 2] ^= 0x01  # one bit, inside the saved weights
    ckpt.write_bytes(bytes(raw))
    again = load_result(run(spec, results, work, threads=1))
    err = capsys.readouterr().err
    assert "is damaged" in err and "the run starts over" in err
    assert ckpt.with_name(ckpt.name + ".unusable").exists()
    fresh = load_result(run(spec, tmp_path / "fresh", tmp_path / "fresh_work", threads=1))
    assert timeless(again) == timeless(fresh)


def test_a_checkpoint_written_before_checksums_still_resumes(tmp_path):
    state = {"step": 3, "agent": {"w": torch.ones(2)}}
    legacy = tmp_path / "old.pt"
    torch.save(state, legacy)
    assert checkpoints.load(legacy)["step"] == 3
    checkpoints.save(tmp_path / "new.pt", state)
    assert (tmp_path / "new.pt").read_bytes().startswith(checkpoints.MAGIC)
    assert torch.equal(checkpoints.load(tmp_path / "new.pt")["agent"]["w"], torch.ones(2))


def test_checkpoint_of_another_protocol_or_config_is_not_resumed(tmp_path, timeless):
    (spec,) = plan("smoke", ["toy"], ["bc"], seeds=[1])
    fresh = load_result(run(spec, tmp_path / "fresh", tmp_path / "w0", threads=1))
    work = tmp_path / "work"
    ckpt = spec.result_path(work).with_suffix(".pt")
    ckpt.parent.mkdir(parents=True)
    torch.save({"protocol_hash": "0" * 16, "config_hash": "0" * 16, "step": 30}, ckpt)
    again = load_result(run(spec, tmp_path / "again", work, threads=1))
    assert timeless(again) == timeless(fresh)


class _Payload:
    """Unpickling this would run code: it must never happen when a checkpoint is loaded."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("damage", ["truncated", "foreign", "unrestorable", "code"])
def test_a_checkpoint_that_cannot_be_used_is_set_aside_and_the_run_starts_over(
        tmp_path, damage, capsys, timeless):
    from benchmark.agent import config_hash, load_method, run_config
    from benchmark.protocol import get

    (spec,) = plan("smoke", ["toy"], ["bc"], seeds=[0])
    fresh = load_result(run(spec, tmp_path / "fresh", tmp_path / "w0", threads=1))
    work = tmp_path / "work"
    ckpt = spec.result_path(work).with_suffix(".pt")
    ckpt.parent.mkdir(parents=True)
    if damage == "truncated":
        ckpt.write_bytes(b"PK\x03\x04 not a whole torch file")
    elif damage == "foreign":
        torch.save([1, 2, 3], ckpt)
    elif damage == "code":
        torch.save({"protocol_hash": "x", "payload": _Payload(str(tmp_path / "ran"))}, ckpt)
    else:  # current hashes, but an agent state this code cannot load
        cfg = run_config(load_method(spec.target), spec.suite, spec.profile)
        torch.save({"protocol_hash": get(spec.suite, spec.profile).hash,
                    "config_hash": config_hash(cfg), "step": 20, "agent": {"policy": {}}}, ckpt)
    again = load_result(run(spec, tmp_path / "again", work, threads=1))
    assert timeless(again) == timeless(fresh)
    assert ckpt.with_name(ckpt.name + ".unusable").exists()
    assert "the run starts over" in capsys.readouterr().err
    assert not (tmp_path / "ran").exists()  # the file's code never ran


def test_each_checkpoint_reports_where_the_run_is(tmp_path, capsys):
    from benchmark.protocol import get

    (spec,) = plan("smoke", ["toy"], ["bc"], seeds=[0])
    run(spec, tmp_path / "results", tmp_path / "work", threads=1)
    p = get("toy", "smoke")
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith(spec.key + ":")]
    assert [ln.split(":")[1].split()[0] for ln in lines] == [
        f"{s:,}/{p.train_steps:,}" for s in p.checkpoint_steps]
    assert all(f"/{p.eval_episodes}" in ln for ln in lines)
