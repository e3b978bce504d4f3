"""bench/diagnostics/curve.py: a curve past the protocol's length is the runner's run, continued."""

import json
import subprocess
import sys
from pathlib import Path

from benchmark.results import load_result
from benchmark.runner import execute, plan

ROOT = Path(__file__).resolve().parents[2]


def _curve(out: Path, steps: int) -> list[dict]:
    subprocess.run([sys.executable, str(ROOT / "bench" / "diagnostics" / "curve.py"),
                    "--suite", "toy", "--profile", "smoke", "--method", "no-sharing",
                    "--steps", str(steps), "--eval-every", "10", "--out", str(out)],
                   check=True, capture_output=True, timeout=300)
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
