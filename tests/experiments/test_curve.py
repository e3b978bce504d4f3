"""experiments/diagnostics/curve.py: a curve past the protocol continues the runner's run."""

import json
import subprocess
import sys
from pathlib import Path

from benchmark.results import load_result
from benchmark.runner import execute, plan

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "experiments" / "diagnostics"))
import curve  # noqa: E402


def _curve(out: Path, steps: int, *extra: str, check: bool = True):
    done = subprocess.run([sys.executable, str(ROOT / "experiments" / "diagnostics" / "curve.py"),
                           "--suite", "toy", "--profile", "smoke", "--method", "no-sharing",
                           "--steps", str(steps), "--eval-every", "10", "--out", str(out),
                           *extra], check=check, capture_output=True, text=True, timeout=300)
    if not check:
        return done
    return [json.loads(line) for line in out.read_text().splitlines()]


def test_the_curve_repeats_the_runners_evaluations_then_goes_on(tmp_path):
    (spec,) = plan("smoke", ["toy"], ["no-sharing"], seeds=[0])
    execute([spec], results_root=tmp_path / "results", work_root=tmp_path / "work",
            show_progress=False, threads=1)
    result = load_result(spec.result_path(tmp_path / "results"))
    recorded = {c.step: {e.task: [ep.success for ep in e.episodes] for e in c.evals}
                for c in result.checkpoints}
    out = tmp_path / "curve.jsonl"
    _curve(out, 20)
    lines = _curve(out, max(recorded) + 20)  # resumed at 20, then past the protocol's length
    evals = {r["step"]: r["success"] for r in lines if r["event"] == "eval"}
    assert sorted(evals) == list(range(10, max(recorded) + 30, 10))
    assert {s: evals[s] for s in recorded} == recorded  # same seeding, updates and evaluation
    assert [r["event"] for r in lines].count("start") == 1


def test_a_setting_changed_by_set_trains_differently_and_is_recorded(tmp_path):
    base = _curve(tmp_path / "base.jsonl", 10)
    swept = _curve(tmp_path / "alpha.jsonl", 10, "--set", "cql.cql_alpha=5.0")
    assert swept[0]["overrides"] == {"cql": {"cql_alpha": 5.0}} and base[0]["overrides"] == {}
    assert swept[1]["train"] != base[1]["train"]
    assert curve.parse_overrides(["cql.encoder=\"standardize\"", "beta=0.3"]) == (
        {"cql": {"encoder": "standardize"}, "beta": 0.3}, "-encoderstandardize-beta0.3")
    bad = _curve(tmp_path / "bad.jsonl", 10, "--set", "cql.no_such_field=1", check=False)
    assert bad.returncode != 0 and "no_such_field" in bad.stderr
    assert not (tmp_path / "bad.jsonl").exists()
    bad = _curve(tmp_path / "bad.jsonl", 10, "--set", "cql.cql_alpha=five", check=False)
    assert bad.returncode != 0 and "not JSON" in bad.stderr


def test_a_curve_is_not_continued_under_another_config(tmp_path):
    out = tmp_path / "curve.jsonl"
    _curve(out, 10)
    before = out.read_bytes(), out.with_suffix(".pt").read_bytes()
    other = _curve(out, 20, "--set", "cql.cql_alpha=5.0", check=False)
    assert other.returncode != 0
    assert "curve.pt" in other.stderr and "config" in other.stderr
    assert (out.read_bytes(), out.with_suffix(".pt").read_bytes()) == before
    assert [r["step"] for r in _curve(out, 20) if r["event"] == "eval"] == [10, 20]


def test_out_dir_holds_the_default_name(tmp_path):
    subprocess.run([sys.executable, str(ROOT / "experiments" / "diagnostics" / "curve.py"),
                    "--suite", "toy", "--profile", "smoke", "--method", "no-sharing",
                    "--steps", "10", "--eval-every", "10", "--out-dir", str(tmp_path)],
                   check=True, capture_output=True, text=True, timeout=300)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "curve-toy-smoke-no-sharing-seed0.jsonl", "curve-toy-smoke-no-sharing-seed0.pt"]
