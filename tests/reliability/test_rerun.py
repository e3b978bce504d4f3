"""A rerun never replaces a result without saying so, and an outside method's source is hashed.

The fault: an outside method's code changes after its result was written. The old result becomes
stale (its recorded source hash no longer matches); `rewardless run` names it and refuses with
status 2; with ``--force`` it reruns and the old file is kept under ``history/``, byte for byte.
"""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

METHOD = '''
import dataclasses
from baselines import bc
from benchmark.agent import method


@dataclasses.dataclass(frozen=True)
class Config(bc.Config):
    pass


@method(name="edited-bc", config=Config, view="unlabeled")
def make(config, spec):
    return bc.BCAgent(config, spec)
'''


def _run(tmp_path: Path, *extra: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "pkg"),
           "REWARDLESS_RUNS": str(tmp_path / "runs")}
    return subprocess.run([sys.executable, "-m", "benchmark.cli", "run", "--profile", "smoke",
                           "--suite", "toy", "--seeds", "0", "--methods", "edited_bc:make",
                           "--results", str(tmp_path / "results"), *extra],
                          capture_output=True, text=True, timeout=300, env=env)


def test_a_changed_outside_method_is_stale_and_rerun_only_with_force_keeping_the_old(tmp_path):
    module = tmp_path / "pkg" / "edited_bc.py"
    module.parent.mkdir()
    module.write_text(METHOD)
    first = _run(tmp_path)
    assert first.returncode == 0, first.stderr
    (path,) = (tmp_path / "results").rglob("seed0.json")
    old_bytes = path.read_bytes()
    source = json.loads(old_bytes)["method_source"]
    assert len(source) == 64

    assert "0 to run" in _run(tmp_path).stdout  # unchanged code: done, nothing reruns

    module.write_text(METHOD + "\n# the learner changed\n")
    refused = _run(tmp_path)
    assert refused.returncode == 2, refused.stderr
    assert f"{path}: stale: made by method source {source[:12]}" in refused.stderr
    assert "--force" in refused.stderr and "Traceback" not in refused.stderr
    assert path.read_bytes() == old_bytes  # untouched

    forced = _run(tmp_path, "--force")
    assert forced.returncode == 0, forced.stderr
    (kept,) = (tmp_path / "results" / "history").rglob("seed0.*.json")
    assert kept.read_bytes() == old_bytes
    assert kept.name == f"seed0.{hashlib.sha256(old_bytes).hexdigest()[:12]}.json"
    assert kept.parent.relative_to(tmp_path / "results" / "history") == \
        path.parent.relative_to(tmp_path / "results")
    assert json.loads(path.read_bytes())["method_source"] not in (None, source)
    assert "0 to run" in _run(tmp_path).stdout  # the history is not a result of the profile


def test_the_suites_own_methods_record_no_source_hash():
    from benchmark.agent import load_method

    assert load_method("cuds").source_hash is None
