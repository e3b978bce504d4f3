"""What a trained example-based classifier (CEBORL, RCE, ORIL) says about the data: a diagnostic.

    python experiments/diagnostics/classifier_probe.py \\
        docs/diagnostics/data/curve-multimodal-cpu-ceborl-door-open-seed0.jsonl [--json OUT]

Reads the curve's start line (run, settings) and its agent state (``<curve>.pt``, the last
evaluation), rebuilds the agent as `curve.py` did, and measures, with the classifier's logit
f(s, a) = log w (w = C / (1 - C), the paper's Q), min over the critics:

* ``by_time``: mean f(s, a_data) on the task's successful episodes, by steps before their first
  success (0-9, 10-49, 50-99, 100+), against the task's failed episodes and the other tasks'
  episodes. A classifier that learned the task ranks these: near success > far > elsewhere.
* ``contrast``: at the first states of the task's successful episodes, f(s, a_data) - f(s, pi(s))
  and the fraction where the data action is rated higher, and f at uniform actions: whether the
  actor has an action to follow there; the mean data and policy action there, per dimension.
* ``start_actions``: mean f(s_0, a_0) at every episode's first state and action, by the task
  that collected it (the multimodal tasks share their start states: only the action tells which
  task an episode will do), the probed task's split into successful and failed episodes.

For a method with a learned reward (ORIL: D(s') from the success examples, then CQL), f is its
CQL critic's Q, and ``reward_by_time`` is ``by_time`` of the reward D(s') it trained on: whether
the reward itself ranks states near success above the rest.

The task's success rows come from the ``labeled:<task>`` view, which the method never sees.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark.data import load  # noqa: E402
from benchmark.files import write_atomic  # noqa: E402
from benchmark.runner import checkpoints  # noqa: E402
from benchmark.runner.loop import setup  # noqa: E402
from benchmark.runner.plan import plan, share_training  # noqa: E402

BINS = ((0, 10), (10, 50), (50, 100), (100, 10**9))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("curve", type=Path, help="a curve.py JSONL (its .pt beside it)")
    ap.add_argument("--json", type=Path, help="write the measurements here")
    ap.add_argument("--starts", type=int, default=5, help="first steps per episode for contrast")
    args = ap.parse_args()
    head = json.loads(args.curve.read_text().splitlines()[0])
    profile, suite, method, task, seed = _parse_run(head["run"])
    state = checkpoints.load(args.curve.with_suffix(".pt"))
    runs = share_training(plan(profile, [suite], [method], seeds=[seed], tasks=[task]))
    (spec,) = [r for r in runs if r.task in (None, task) or task in r.covers]
    s = setup(spec, overrides=head.get("overrides") or None)
    _, agent = s.fresh()
    agent.load_state_dict(state["agent"])
    s.env.close()
    learner = agent.learner
    data = load(s.protocol.dataset_id, f"labeled:{task}", images=False)
    source = getattr(agent, "reward_source", None)
    reward = source.probability if hasattr(source, "probability") else None
    out = {"curve": str(args.curve), "step": state["step"], "task": task,
           **probe(learner, data, task, args.starts, reward)}
    print(json.dumps(out, indent=1))
    if args.json:
        write_atomic(args.json, json.dumps(out, indent=1) + "\n")


def _parse_run(key: str) -> tuple[str, str, str, str, int]:
    """``cpu/multimodal/ceborl/door-open/seed0`` -> its parts."""
    profile, suite, method, task, seed = key.split("/")
    return profile, suite, method, task, int(seed.removeprefix("seed"))


def probe(learner, data, task: str, starts: int, learned_reward=None) -> dict:
    """The measurements of the module docstring (`learned_reward`: s' -> D(s'), if any)."""
    k = data.tasks.index(task)
    reward = np.nan_to_num(np.asarray(data.rewards, float).reshape(len(data), -1)[:, 0])
    own = data.task_ids == k
    eps = data.episode_ids
    first_success: dict[int, int] = {}
    for i in np.flatnonzero(own & (reward > 0)):
        first_success.setdefault(int(eps[i]), i)
    f = logits(learner, data.observations, data.actions)
    ids, first_rows = np.unique(eps, return_index=True)
    starts_of = dict(zip(ids.tolist(), first_rows.tolist(), strict=True))  # episode -> first row
    groups = {f"success_{lo}-{hi if hi < 10**9 else ''}_before":
              [i for e, j in first_success.items() for i in range(starts_of[e], j + 1)
               if lo <= j - i < hi] for lo, hi in BINS}
    groups["task_failed_episodes"] = own & ~np.isin(eps, list(first_success))
    groups["other_tasks"] = ~own
    by_time = {name: _mean(f[rows]) for name, rows in groups.items()}
    extra = {}
    if learned_reward is not None:
        r = learned_reward(data.next_observations)
        extra["reward_by_time"] = {name: _mean(r[rows]) for name, rows in groups.items()}
    first = np.array([i for e, j in first_success.items()  # within the episode, up to success
                      for i in range(starts_of[e], min(starts_of[e] + starts, j + 1))],
                     dtype=np.int64)
    start_actions = {name: _mean(f[first_rows[data.task_ids[first_rows] == i]])
                     for i, name in enumerate(data.tasks)}
    ok = np.isin(ids, list(first_success))
    start_actions[f"{task}_successful"] = _mean(f[first_rows[own[first_rows] & ok]])
    start_actions[f"{task}_failed"] = _mean(f[first_rows[own[first_rows] & ~ok]])
    if not len(first):  # no successful episode of the task in these data
        return {"successful_episodes": 0, "by_time": by_time, **extra,
                "start_actions": start_actions, "contrast": None}
    obs = data.observations[first]
    with torch.no_grad():
        pi = learner.act(obs, deterministic=True)
    f_pi = logits(learner, obs, pi)
    rng = np.random.default_rng(0)
    uniform = rng.uniform(-1, 1, size=(len(first), data.actions.shape[1])).astype(np.float32)
    f_u = logits(learner, obs, uniform)
    diff = f[first] - f_pi
    return {"successful_episodes": len(first_success), "by_time": by_time, **extra,
            "start_actions": start_actions, "contrast": {
        "f_data": _mean(f[first]), "f_pi": _mean(f_pi), "f_uniform": _mean(f_u),
        "diff_mean": _mean(diff), "data_higher": float((diff > 0).mean()),
        "action_dist": float(np.linalg.norm(data.actions[first] - pi, axis=1).mean()),
        "data_action_mean": [round(float(x), 3) for x in data.actions[first].mean(0)],
        "pi_action_mean": [round(float(x), 3) for x in np.asarray(pi).mean(0)],
        "states": len(first)}}


def logits(learner, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """min over critics of f(s, a) (the classifier's logit), no gradients."""
    return learner.q_values(obs, torch.as_tensor(actions, dtype=torch.float32)).cpu().numpy()


def _mean(x: np.ndarray) -> float:
    return float(np.mean(x)) if len(x) else float("nan")


if __name__ == "__main__":
    main()
