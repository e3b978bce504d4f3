"""The regression check catches known learner bugs: each is injected, and the check must fail.

Each mutation edits a copy of ``baselines/`` (an exact text replacement that must match once, so a
refactor that moves the code fails here instead of silently testing nothing) and runs the real
command, ``python -m benchmark.cli regression check``, with that copy first on PYTHONPATH: the
runner's spawned workers inherit it and import the mutant like the CI check imports the real
code. Only the methods each bug reaches are checked, at one seed, so the whole file takes a few
minutes on 2 cores (``make regression`` runs it after the check; ``make test`` skips it).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.regression

REPO = Path(__file__).resolve().parents[1]

#: name -> (edits: (file under baselines/, text, replacement), the methods to check).
MUTATIONS = {
    # CQL's conservative term and RCE's own one, minimised with the wrong sign.
    "conservative-sign-flipped": ([
        ("learners/cql.py", "conservative = c.cql_alpha * gap",
         "conservative = -c.cql_alpha * gap"),
        ("learners/rce.py", 'return f_data, c.cql_alpha * gap, {"critic/cql_gap"',
         'return f_data, -c.cql_alpha * gap, {"critic/cql_gap"'),
    ], ["no-sharing", "rce"]),
    # Every training reward of the multi-task CQL agents is 0 (No Sharing still scores 1.0 on
    # toy: only its statistics show it).
    "rewards-zeroed": ([
        ("learners/multitask.py",
         'batch["rewards"] = self.reward_source.rewards(batch).astype(np.float32)',
         'batch["rewards"] = 0.0 * self.reward_source.rewards(batch).astype(np.float32)'),
    ], ["no-sharing", "vice"]),
    # The actor's optimizer group (CQL, RCE: the shared core) and BC's optimizer at lr 0.
    "actor-never-stepped": ([
        ("learners/cql.py", '{"params": list(self.actor.parameters()), "lr": c.actor_lr}',
         '{"params": list(self.actor.parameters()), "lr": 0.0}'),
        ("bc.py", "torch.optim.Adam(params, lr=config.lr)", "torch.optim.Adam(params, lr=0.0)"),
    ], ["bc", "rce"]),
    # CEBORL's own conservative term (Eq. 10 (a)) minimised with the wrong sign.
    "ceborl-conservative-sign-flipped": ([
        ("ceborl.py", "return f[..., 0], self.beta * term,",
         "return f[..., 0], -self.beta * term,"),
    ], ["ceborl"]),
    # ORIL's classifier draws its positives from the data instead of the success examples (it
    # can no longer tell success from the rest: every row's reward ~0.5).
    "examples-ignored-by-the-classifier": ([
        ("components/rewards.py",
         "x.append(index_observations(pos, rng.integers(0, num_observations(pos), half)))",
         "x.append(next_obs(rng.integers(0, n_rows, half)))"),
    ], ["oril"]),
    # d-CQL rewards the distance to the goal examples instead of minus it.
    "goal-distance-sign-flipped": ([
        ("components/rewards.py", "out[rows] = -d.mean(1).numpy()",
         "out[rows] = d.mean(1).numpy()"),
    ], ["d-cql"]),
    # Shared rows keep their source task's one-hot (the sampler skips the relabeling; own rows
    # carry their own task's already). UDS still scores 1.0 on toy.
    "task-indicator-not-relabeled": ([
        ("learners/multitask.py",
         'if self.relabel is not None:\n            batch["observations"]',
         'if False:\n            batch["observations"]'),
    ], ["uds", "rce"]),
}

#: The control: the harness itself (a copy of baselines/ first on PYTHONPATH) must pass on the
#: unmutated code, or every mutation would "fail" for nothing. One method of each learner kind
#: suffices: that the unmutated methods pass at seed 0 is what `make regression`'s check, run
#: just before on the real code at the same seeds, shows for all of them.
UNMUTATED = ["no-sharing", "rce"]


def _check(tmp_path: Path, edits: list[tuple[str, str, str]], methods: list[str]) -> tuple[
        int, dict, str]:
    """Run the check on a copy of baselines/ with `edits`; (exit status, JSON report, output)."""
    root = tmp_path / "code"
    shutil.copytree(REPO / "baselines", root / "baselines",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for rel, old, new in edits:
        path = root / "baselines" / rel
        text = path.read_text()
        assert text.count(old) == 1, f"{rel}: the mutation's text {old!r} is not there once"
        path.write_text(text.replace(old, new))
    report = tmp_path / "report.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), str(REPO)])}
    # cwd = the copy, so that neither `python -m`'s first path entry nor the runner's spawned
    # workers find the checkout's own baselines/ first.
    proc = subprocess.run(
        [sys.executable, "-m", "benchmark.cli", "regression", "check", "--seeds", "0",
         "--methods", ",".join(methods), "--workers", "2", "--json", str(report),
         "--bands", str(REPO / "leaderboard" / "regression" / "bands.json")],
        cwd=root, env=env, capture_output=True, text=True, timeout=600)
    output = proc.stdout + proc.stderr
    assert report.exists(), output
    return proc.returncode, json.loads(report.read_text()), output


def test_unmutated_code_passes(tmp_path):
    code, report, output = _check(tmp_path, [], UNMUTATED)
    assert code == 0 and report["passed"], output


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_mutation_fails_the_check(tmp_path, name):
    edits, methods = MUTATIONS[name]
    code, report, output = _check(tmp_path, edits, methods)
    assert code == 1, output
    failed = {f["method"] for f in report["failures"]}
    assert failed == set(methods), output  # every method the bug reaches, and nothing else
    assert "regression check FAILED" in output and "expected" in output
