"""experiments/diagnostics/failure_values.py: the critic's values at failure states vs the rest."""

import sys
from pathlib import Path

import numpy as np

from benchmark import envs, protocol
from benchmark.data import get

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "experiments" / "diagnostics"))
import failure_values  # noqa: E402


def test_rows_into_failure_states_are_reported_apart(monkeypatch, capsys):
    get(protocol.get("antmaze-medium", "smoke").dataset_id)  # a fresh cache regenerates it
    # The tiny data's random ant seldom falls: call every third next state a failure.
    monkeypatch.setattr(envs.Domain, "failed",
                        lambda self, obs: np.arange(len(np.asarray(obs))) % 3 == 0)
    monkeypatch.setattr(sys, "argv", ["failure_values.py", "--suite", "antmaze-medium",
                                      "--profile", "smoke", "--method", "no-sharing",
                                      "--state", "-"])
    failure_values.main()
    out = capsys.readouterr().out.splitlines()
    assert "rows end in a failure state" in out[0]
    names = ["max |z| of s'", "Q(s', pi(s'))", "Q(s, a_data)", "Q(s, a~U) - Q(s, a_data)"]
    assert [line.split("failure:")[0].strip() for line in out[1:]] == names
    for line in out[1:]:
        numbers = line.split("failure:")[1].replace("others:", "/").split("/")
        assert len(numbers) == 6 and np.isfinite([float(x) for x in numbers]).all()
