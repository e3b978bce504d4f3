"""experiments/diagnostics/classifier_probe.py: a curve's classifier, probed on its own data."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from benchmark import protocol
from benchmark.data import get

ROOT = Path(__file__).resolve().parents[2]
DIAG = ROOT / "experiments" / "diagnostics"


@pytest.mark.parametrize(("method", "setting"), [("ceborl", "beta=3.0"), ("oril", None)])
def test_the_probe_reads_a_curves_agent_and_measures_its_logits(tmp_path, method, setting):
    p = protocol.get("multimodal", "smoke")
    for dataset_id in (p.dataset_id, p.success_examples_id):
        get(dataset_id)
    curve = tmp_path / "curve.jsonl"
    subprocess.run([sys.executable, str(DIAG / "curve.py"), "--suite", "multimodal", "--profile",
                    "smoke", "--method", method, "--task", "plate-slide", "--steps", "20",
                    "--eval-every", "20", *(["--set", setting] if setting else []),
                    "--out", str(curve)], check=True, capture_output=True, timeout=600)
    out = tmp_path / "probe.json"
    subprocess.run([sys.executable, str(DIAG / "classifier_probe.py"), str(curve), "--json",
                    str(out)], check=True, capture_output=True, timeout=600)
    probe = json.loads(out.read_text())
    assert probe["step"] == 20 and probe["task"] == "plate-slide"
    assert set(probe["by_time"]) >= {"task_failed_episodes", "other_tasks"}
    assert probe["successful_episodes"] > 0  # plate-slide succeeds in the tiny data
    c = probe["contrast"]
    assert 0.0 <= c["data_higher"] <= 1.0 and 0 < c["states"] <= 5 * probe["successful_episodes"]
    assert abs(c["diff_mean"] - (c["f_data"] - c["f_pi"])) < 1e-4
    assert all(isinstance(v, float) for v in (c["f_data"], c["f_pi"], c["f_uniform"]))
    assert len(c["data_action_mean"]) == len(c["pi_action_mean"]) == 4  # Meta-World's actions
    starts = probe["start_actions"]
    assert set(starts) >= {"dial-turn", "plate-slide", "plate-slide_successful"}
    assert all(isinstance(v, float) for v in starts.values())
    if method == "oril":  # a learned reward: D(s') in [0, 1] over the same groups of rows
        rewards = probe["reward_by_time"]
        assert set(rewards) == set(probe["by_time"])
        assert all(0.0 <= v <= 1.0 for v in rewards.values() if v == v)  # NaN: an empty group
    else:  # the classifier is the critic: no separate reward
        assert "reward_by_time" not in probe
