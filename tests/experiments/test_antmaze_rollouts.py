"""antmaze_rollouts.py (experiments/diagnostics): one line per evaluation episode, as evaluated."""

import re
import sys
from pathlib import Path

from benchmark import protocol
from benchmark.data import get

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "experiments" / "diagnostics"))
import antmaze_rollouts  # noqa: E402

LINE = re.compile(r"  (goal-\d+-\d+) seed (\d+): (yes|no) +path +[\d.]+ +([\d.]+) -> +[\d.]+ "
                  r"\((\d+)\) -> +[\d.]+  (never|\d+)$")


def test_every_task_gets_its_episodes_from_the_protocols_seeds(monkeypatch, capsys):
    p = protocol.get("antmaze-medium", "smoke")
    get(p.dataset_id)  # a fresh cache regenerates it
    monkeypatch.setattr(sys, "argv", ["antmaze_rollouts.py", "--suite", "antmaze-medium",
                                      "--profile", "smoke", "--method", "no-sharing",
                                      "--state", "-", "--episodes", "1"])
    antmaze_rollouts.main()
    lines = capsys.readouterr().out.splitlines()[1:]
    matches = [LINE.match(line) for line in lines]
    assert all(matches), lines
    assert [m.group(1) for m in matches] == list(p.tasks)
    assert {int(m.group(2)) for m in matches} == {p.eval_seeds[0]}
    assert all(float(m.group(4)) > 1.0 for m in matches)  # no goal is at the start
