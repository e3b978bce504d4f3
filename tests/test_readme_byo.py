"""The README's bring-your-own sequence works as written (issue 48): run, check, add, build.

The block after ``<!-- byo-sequence`` in README.md is run verbatim by bash, from an empty
folder, with only the roots a user's checkout would have pointed at temporary folders (the
submissions, the site, the checkpoints), so the test cannot touch the committed tree.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUTSIDE = "examples.my_method.method:make"


def _byo_block() -> str:
    text = (ROOT / "README.md").read_text()
    found = re.search(r"<!-- byo-sequence.*?-->\s*```bash\n(.*?)```", text, re.S)
    assert found, "README.md has no byo-sequence block"
    return found.group(1)


def _env(tmp_path: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("REWARDLESS_")}
    env.update(PYTHONPATH=str(ROOT), PATH=f"{Path(sys.executable).parent}:{env['PATH']}",
               REWARDLESS_SUBMISSIONS=str(tmp_path / "submissions"),
               REWARDLESS_SITE=str(tmp_path / "site"), REWARDLESS_RUNS=str(tmp_path / "runs"),
               REWARDLESS_OWN_RESULTS=str(tmp_path / "own"))
    if "REWARDLESS_DATA" in os.environ:
        env["REWARDLESS_DATA"] = os.environ["REWARDLESS_DATA"]
    return env


def test_the_readme_sequence_runs_checks_adds_and_builds(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    done = subprocess.run(["bash", "-euo", "pipefail", "-c", _byo_block()], cwd=work,
                          env=_env(tmp_path), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    added = tmp_path / "submissions" / "success-filtered-bc"
    assert (added / "submission.toml").is_file()
    assert list(added.rglob("seed*.json"))
    page = (tmp_path / "site" / "index.html").read_text()
    assert "success-filtered-bc" in page


def test_an_outside_method_never_writes_into_the_committed_results(tmp_path):
    base = [sys.executable, "-m", "benchmark.cli", "run", "--profile", "smoke", "--suite",
            "toy", "--seeds", "0"]
    env = _env(tmp_path)
    ran = subprocess.run([*base, "--methods", OUTSIDE], env=env, capture_output=True,
                         text=True, timeout=300)
    assert ran.returncode == 0, ran.stderr[-3000:]
    assert (tmp_path / "own" / "smoke" / "toy" / "success-filtered-bc" / "seed0.json").is_file()
    assert not (ROOT / "leaderboard" / "results" / "smoke" / "toy" / "success-filtered-bc").exists()
    mixed = subprocess.run([*base, "--methods", f"{OUTSIDE},bc"], env=env, capture_output=True,
                           text=True, timeout=300)
    assert mixed.returncode == 2
    assert "success-filtered-bc is not a reference baseline" in mixed.stderr
    assert str(tmp_path / "own") in mixed.stderr
