"""experiments/diagnostics/choose_length.py: the shortest length whose final-3 scores stay put."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TASKS = ("a", "b")


def _log(folder: Path, name: str, rates: dict[int, tuple[int, int]]) -> None:
    """A screen log: at each step, successes out of 10 for tasks a and b."""
    lines = [{"event": "start", "name": name}]
    for step, (a, b) in rates.items():
        lines.append({"event": "eval", "step": step,
                      "success": {"a": [True] * a + [False] * (10 - a),
                                  "b": [True] * b + [False] * (10 - b)}})
    lines.append({"event": "eval", "step": 5000, "success": {"a": [False] * 10,
                                                            "b": [False] * 10}})  # repeat: ignored
    (folder / f"{name}.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))


def _choose(folder: Path, *groups: str, tol: float = 15, rule: bool | str = False,
            extra: tuple[str, ...] = ()) -> dict:
    out = folder / "choice.json"
    subprocess.run([sys.executable, str(ROOT / "experiments" / "diagnostics" / "choose_length.py"),
                    *[x for g in groups for x in ("--group", g)], "--tol", str(tol),
                    "--data", str(folder), "--json", str(out), *(["--rule"] if rule is True else [
                        "--rule", rule] if rule else []),
                    *extra], check=True, capture_output=True, timeout=120)
    return json.loads(out.read_text())


def test_the_first_length_after_which_scores_stay_within_the_tolerance(tmp_path):
    steps = range(5000, 80001, 5000)
    # seed 0 climbs to 8/10 on task a by 30k and stays; task b flat at 2/10
    _log(tmp_path, "s0", {s: (min(8, s // 5000 * 2), 2) for s in steps})
    _log(tmp_path, "s1", {s: (8 if s >= 30000 else 0, 2) for s in steps})
    got = _choose(tmp_path, "m=s0,s1")
    # S(15k) on task a = mean over seeds of the rate over 5k, 10k, 15k: s0 (2+4+6)/30, s1 0
    assert abs(got["scores"]["m"]["a"]["15000"] - 100 * (12 / 30) / 2) < 1e-9
    # at 35k s1's window (25k, 30k, 35k) is 0, 8, 8: S = (80 + 53.3) / 2, 13.3 below the plateau
    assert abs(got["deviation"]["m"]["35000"] - 40 / 3) < 1e-9
    assert got["chosen"] == 35000  # within 15 points of every later score
    assert 80000 not in got["stable"]  # no lookahead at the end of the curves
    assert _choose(tmp_path, "m=s0,s1", tol=10)["chosen"] == 40000  # the plateau's first window


def test_after_admits_only_lengths_scored_wholly_past_a_warm_up(tmp_path):
    # 0/10 through a 40k warm-up and after it: flat, so stable from the first window (15k) ...
    _log(tmp_path, "s0", {s: (0, 0) for s in range(5000, 80001, 5000)})
    assert _choose(tmp_path, "m=s0")["chosen"] == 15000
    # ... but with --after 40000 the first window of 3 wholly past it is 45k, 50k, 55k
    got = _choose(tmp_path, "m=s0", extra=("--after", "40000"))
    assert (got["after"], got["chosen"], got["stable"][0]) == (40000, 55000, 55000)
    got = _choose(tmp_path, "m=s0", rule=True, extra=("--after", "75000"))
    assert got["chosen"] is None  # no window past 75k leaves 20k of lookahead


def test_a_curve_that_keeps_swinging_has_no_stable_length(tmp_path):
    steps = range(5000, 60001, 5000)
    _log(tmp_path, "s0", {s: (10 if (s // 5000) % 6 < 3 else 0, 5) for s in steps})
    assert _choose(tmp_path, "m=s0")["chosen"] is None
    assert _choose(tmp_path, "m=s0", tol=100)["chosen"] == 15000


def test_the_rule_takes_its_first_step_that_finds_a_length(tmp_path):
    steps = range(5000, 80001, 5000)
    _log(tmp_path, "flat", {s: (min(8, s // 5000 * 2), 2) for s in steps})
    got = _choose(tmp_path, "m=flat", tol=0, rule=True)  # --tol is the rule's, not ours
    assert (got["rule_step"], got["scored"], got["tol"]) == (1, 3, 15.0)
    assert got["chosen"] == 25000  # windows of 3 from 30k on all read 8/10; 25k is 6, 8, 8
    # Alternating 10/10 and 0/10 a checkpoint: a final-3 score swings by 33 points, a final-5
    # one by 20 (60% or 40%), so only the third step (final 5, 20 points) finds a length.
    _log(tmp_path, "alt", {s: (10 * ((s // 5000) % 2), 2) for s in steps})
    got = _choose(tmp_path, "m=alt", rule=True)
    assert (got["rule_step"], got["scored"], got["tol"]) == (3, 5, 20.0)
    assert got["chosen"] == 25000


def test_the_rule_falls_back_to_the_longest_candidate(tmp_path):
    steps = range(5000, 80001, 5000)
    # 5 checkpoints solved, 5 failed, again: every window of 3 or 5 slides between 0 and 100%
    _log(tmp_path, "s0", {s: (10 if (s // 5000) % 10 < 5 else 0, 5) for s in steps})
    got = _choose(tmp_path, "m=s0", rule=True)
    assert got["stable"] == [] and got["rule_step"] == 4 and got["scored"] == 5
    assert got["chosen"] == 60000  # 80k of curve, 20k of lookahead


def test_the_multimodal_rule_scores_the_final_5_from_its_first_step(tmp_path):
    steps = range(5000, 80001, 5000)
    _log(tmp_path, "flat", {s: (min(8, s // 5000 * 2), 2) for s in steps})
    got = _choose(tmp_path, "m=flat", rule="multimodal")
    assert (got["rule_step"], got["scored"], got["tol"]) == (1, 5, 15.0)
    assert got["chosen"] == 30000  # 30k: 4, 6, 8, 8, 8 /10 (68%), 12 below the plateau
    _log(tmp_path, "alt", {s: (10 * ((s // 5000) % 2), 2) for s in steps})
    assert _choose(tmp_path, "m=alt", rule="multimodal")["rule_step"] == 2
    _log(tmp_path, "s0", {s: (10 if (s // 5000) % 10 < 5 else 0, 5) for s in steps})
    got = _choose(tmp_path, "m=s0", rule="multimodal")
    assert (got["rule_step"], got["chosen"]) == (3, 60000)


def test_the_plot_draws_what_the_rule_reads(tmp_path):
    steps = range(5000, 80001, 5000)
    _log(tmp_path, "s0", {s: (min(8, s // 5000 * 2), 2) for s in steps})
    png = tmp_path / "choice.png"
    assert _choose(tmp_path, "m=s0", rule=True, extra=("--plot", str(png)))["chosen"] == 25000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp left
