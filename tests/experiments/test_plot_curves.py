"""experiments/diagnostics/plot_curves.py: curve.py logs to one PNG; a broken log is named."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "experiments" / "diagnostics" / "plot_curves.py"


def _log(path: Path, rates: list[int]) -> Path:
    lines = [{"event": "start", "run": "cpu/multimodal/ceborl/door-open/seed0"}]
    lines += [{"event": "eval", "step": 1000 * (i + 1),
               "success": {"door-open": [True] * r + [False] * (10 - r)},
               "train": {"critic/w_mean": 1.0 + i}} for i, r in enumerate(rates)]
    path.write_text("".join(json.dumps(x) + "\n" for x in lines))
    return path


def test_plots_two_logs_and_names_a_broken_one(tmp_path):
    a = _log(tmp_path / "curve-x-seed0.jsonl", [0, 3, 7])
    b = _log(tmp_path / "curve-x-seed0-beta0.1.jsonl", [1, 1])
    out = tmp_path / "plot.png"
    run = subprocess.run([sys.executable, str(SCRIPT), str(a), str(b), "--out", str(out),
                          "--scalars", "critic/w_mean"], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "curve-bad.jsonl"
    bad.write_text(a.read_text() + "{not json\n")
    run = subprocess.run([sys.executable, str(SCRIPT), str(bad), "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode != 0 and f"{bad}:5: not JSON" in run.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"  # the earlier plot is left whole
