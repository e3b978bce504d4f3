"""bench/sweeps/save_checkpoints.sh stages the checkpoints of the runs under way, and only those."""

import re
import shutil
import subprocess
from pathlib import Path

from benchmark.protocol import PROFILES

SCRIPT = Path(__file__).resolve().parents[2] / "bench" / "sweeps" / "save_checkpoints.sh"


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True,
                          text=True, timeout=60).stdout


def test_the_scripts_profiles_are_the_protocols():
    (listed,) = re.findall(r"^profiles=\((.*)\)$", SCRIPT.read_text(), flags=re.M)
    assert tuple(listed.split()) == PROFILES


def test_it_stages_live_run_checkpoints_and_unstages_finished_ones(tmp_path):
    repo = tmp_path / "repo"
    (repo / "bench" / "sweeps").mkdir(parents=True)
    shutil.copy(SCRIPT, repo / "bench" / "sweeps" / SCRIPT.name)
    (repo / ".gitignore").write_text("/runs/\n")
    _git(repo, "init", "-q")
    ck = repo / "runs" / "checkpoints"
    files = {"live": ck / "cpu" / "antmaze-medium" / "vice" / "seed0.pt",
             "done": ck / "cpu" / "antmaze-medium" / "uds" / "seed0.pt",
             "final": ck / "final" / "cpu" / "antmaze-medium" / "uds" / "seed0.pt",
             "reacher": ck / "antmaze" / "ant-goal-reacher-v2" / "checkpoint.pt"}
    for f in files.values():
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_bytes(b"x")
    _git(repo, "add", "-f", str(files["done"]))  # committed by an earlier stop, finished since
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "stop")
    files["done"].unlink()
    subprocess.run(["bash", str(repo / "bench" / "sweeps" / SCRIPT.name)], check=True,
                   capture_output=True, timeout=60)
    staged = {tuple(line.split("\t")) for line in
              _git(repo, "diff", "--cached", "--no-renames", "--name-status").splitlines()}
    assert staged == {("A", "runs/checkpoints/cpu/antmaze-medium/vice/seed0.pt"),
                      ("D", "runs/checkpoints/cpu/antmaze-medium/uds/seed0.pt")}
