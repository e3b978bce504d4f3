"""code_version: the checkout's commit, +dirty only when code changed (not a screen's log)."""

import subprocess

import pytest

from benchmark import paths, provenance


@pytest.fixture
def checkout(tmp_path, monkeypatch):
    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    for rel in ("benchmark/x.py", "docs/diagnostics/data/curve.jsonl", "runs/diagnostics/a.pt",
                "leaderboard/results/r.json", "README.md"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("0\n")
    git("add", "-A")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "first")
    monkeypatch.setattr(paths, "checkout", lambda: tmp_path)
    return tmp_path


def _version():
    provenance.code_version.cache_clear()
    try:
        return provenance.code_version()
    finally:
        provenance.code_version.cache_clear()


def test_logs_results_and_prose_do_not_make_the_code_dirty(checkout):
    clean = _version()
    assert len(clean) == 12 and "+dirty" not in clean
    for rel in ("docs/diagnostics/data/curve.jsonl", "runs/diagnostics/a.pt",
                "leaderboard/results/r.json", "README.md"):
        (checkout / rel).write_text("1\n")
    (checkout / "notes.txt").write_text("untracked\n")
    assert _version() == clean
    (checkout / "benchmark" / "x.py").write_text("1\n")
    assert _version() == clean + "+dirty"
