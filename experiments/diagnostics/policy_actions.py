"""Where a door/drawer CQL policy moves the hand, beside where the data's successful episodes do.

    python experiments/diagnostics/policy_actions.py --method no-sharing \
        --checkpoint runs/diagnostics/ns-cpu.pt [--episodes 4] \
        [--out docs/diagnostics/data/policy-actions-ns-cpu.json]

Issue 11 asks why the CQL family scores 0 on door-open, door-close and drawer-open. The critic
diagnostics (cql_screen.py) measure values and action contrasts; this measures behaviour. For a
checkpoint of `cql_screen.py` (``runs/diagnostics/<name>.pt``) or of the runner
(``runs/checkpoints/cpu/doordrawer/<method>/seed<k>.pt``) it rolls out the policy (act(), as the
evaluation does) from the cpu protocol's first evaluation reset seeds of each hard task and
reports, per episode, the hand-to-object distance (start, minimum and when, end; the task's
object: the door handle or the drawer handle, from the observation) and the mean action over the
first 20 steps; beside it the same numbers for the dataset's successful episodes of that task
(their first 20 actions and when they first succeed) and the mean action of those episodes by
phase: the approach, and around the first success (15 steps before to 30 after); and the
critic's values at those episodes' start states for four actions (`start_values`). Observation
layout: benchmark/envs/doordrawer/env.py (hand 0:3, door handle 4:7, drawer handle 11:14).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark import protocol as protocol_mod  # noqa: E402
from benchmark.agent import AgentSpec, load_method, run_config  # noqa: E402
from benchmark.data import load, views  # noqa: E402
from benchmark.evaluate import make_env  # noqa: E402
from benchmark.provenance import code_version, hardware  # noqa: E402
from benchmark.runner import checkpoints  # noqa: E402
from benchmark.runner.loop import load_data  # noqa: E402

HARD = ("door-open", "door-close", "drawer-open")
HAND = slice(0, 3)
OBJECT = {"door": slice(4, 7), "drawer": slice(11, 14)}
EARLY = 20


def _object(task: str) -> slice:
    return OBJECT[task.split("-")[0]]


def load_agent(method: str, checkpoint: Path) -> tuple[object, int]:
    """The checkpoint's agent (a `cql_screen.py` or runner checkpoint) and its step."""
    p = protocol_mod.get("doordrawer", "cpu")
    m = load_method(method)
    state = checkpoints.load(checkpoint)
    base = run_config(m, "doordrawer", "cpu")
    # The learner's own settings as saved (a screen overrides some: dtype, alpha, samples...).
    saved = state["agent"]["learner"]["config"]
    known = {f.name for f in dataclasses.fields(base.cql)}
    cfg = dataclasses.replace(base, cql=dataclasses.replace(base.cql, **{
        k: tuple(v) if isinstance(v, list) else v for k, v in saved.items() if k in known}))
    env = make_env(p)
    agent = m(cfg, AgentSpec("doordrawer", p.tasks, None, env.observation_space,
                             env.action_space, load_data(m, p, None)[0], None, 0))
    env.close()
    agent.load_state_dict(state["agent"])
    return agent, int(state["step"])


def policy_episodes(agent, step: int, episodes: int) -> dict:
    """Roll out the agent's policy on each hard task; per-episode distances and actions."""
    p = protocol_mod.get("doordrawer", "cpu")
    env = make_env(p)
    out = {"step": step, "tasks": {}}
    with torch.no_grad():
        for task in HARD:
            rows = []
            for seed in p.eval_seeds[:episodes]:
                obs, _ = env.reset(seed=int(seed), options={"task": task})
                dist, acts, success = [], [], False
                for _ in range(200):
                    a = np.asarray(agent.act(obs, task), np.float32)
                    acts.append(a)
                    dist.append(float(np.linalg.norm(obs[HAND] - obs[_object(task)])))
                    obs, _, terminated, truncated, info = env.step(np.clip(a, -1, 1))
                    success |= bool(info["success"])
                    if terminated or truncated:
                        break
                rows.append(_summary(int(seed), np.array(dist), np.array(acts), success, None))
            out["tasks"][task] = rows
    env.close()
    return out


def data_episodes(episodes: int) -> dict:
    """The dataset's successful episodes of each hard task: the same numbers."""
    p = protocol_mod.get("doordrawer", "cpu")
    d = load(p.dataset_id, view=views.oracle())
    out = {}
    for ti, task in enumerate(p.tasks):
        if task not in HARD:
            continue
        rows = np.flatnonzero(d.task_ids == ti)
        n = len(rows) // 200
        o, a = d.observations[rows].reshape(n, 200, -1), d.actions[rows].reshape(n, 200, -1)
        r = d.rewards[rows][:, ti].reshape(n, 200)
        dist = np.linalg.norm(o[..., HAND] - o[..., _object(task)], axis=-1)
        solved = np.flatnonzero(r.max(1) > 0)
        first = r.argmax(1)
        # The data's actions by phase of the solved episodes: before the last 15 steps ahead of
        # the first success (approach), and from 15 before to 30 after it (the rewarded phase).
        approach = np.concatenate([a[k, :max(first[k] - 15, 1)] for k in solved])
        rewarded = np.concatenate([a[k, max(first[k] - 15, 0):first[k] + 30] for k in solved])
        out[task] = {"episodes": int(n), "solved": int(len(solved)),
                     "approach_mean_action": [round(float(x), 2) for x in approach.mean(0)],
                     "rewarded_mean_action": [round(float(x), 2) for x in rewarded.mean(0)],
                     "shown": [
            _summary(int(k), dist[k], a[k], True, int(r[k].argmax())) for k in solved[:episodes]]}
    return out


def start_values(agent, data: dict, states: int = 20) -> dict:
    """Q at the solved episodes' start states of each hard task, for four actions.

    min over critics of Q(s0, a) for a = the episode's own first action, the approach and the
    rewarded-phase mean actions (`data_episodes`), and pi(s0); plus the share of start states
    where the rewarded-phase action is valued above the episode's own first action.
    """
    p = protocol_mod.get("doordrawer", "cpu")
    d = load(p.dataset_id, view=views.oracle())
    out = {}
    with torch.no_grad():
        for ti, task in enumerate(p.tasks):
            if task not in HARD:
                continue
            rows = np.flatnonzero(d.task_ids == ti)
            n = len(rows) // 200
            r = d.rewards[rows][:, ti].reshape(n, 200)
            starts = rows.reshape(n, 200)[r.max(1) > 0][:states, 0]
            s0 = d.observations[starts]
            k = len(s0)
            acts = {"own first action": d.actions[starts],
                    "approach mean": np.tile(data[task]["approach_mean_action"], (k, 1)),
                    "rewarded-phase mean": np.tile(data[task]["rewarded_mean_action"], (k, 1)),
                    "pi(s0)": np.stack([agent.act(o, task) for o in s0])}
            q = {name: agent.learner.q_values(s0, torch.as_tensor(a, dtype=torch.float32)).numpy()
                 for name, a in acts.items()}
            out[task] = {"start_states": k, **{name: round(float(v.mean()), 2)
                                                for name, v in q.items()},
                         "share_rewarded_above_own": round(float(
                             (q["rewarded-phase mean"] > q["own first action"]).mean()), 2)}
    return out


def _summary(key: int, dist: np.ndarray, acts: np.ndarray, success: bool,
             first: int | None) -> dict:
    return {"episode": key, "success": bool(success), "first_success": first,
            "dist_start": round(float(dist[0]), 3), "dist_min": round(float(dist.min()), 3),
            "dist_min_step": int(dist.argmin()), "dist_end": round(float(dist[-1]), 3),
            "mean_action_first20": [round(float(x), 2) for x in acts[:EARLY].mean(0)],
            "saturated_share": round(float((np.abs(acts) > 0.99).mean()), 2)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--method", default="no-sharing")
    ap.add_argument("--checkpoint", type=Path, required=True)
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    torch.set_num_threads(1)
    agent, step = load_agent(args.method, args.checkpoint)
    report = {"method": args.method, "checkpoint": str(args.checkpoint),
              "policy": policy_episodes(agent, step, args.episodes),
              "data": data_episodes(args.episodes), "code": code_version(),
              "cpu": hardware().get("cpu")}
    report["start_values"] = start_values(agent, report["data"])
    for task in HARD:
        v = report["start_values"][task]
        print(f"Q at {v['start_states']} solved start states of {task}: " + ", ".join(
            f"{k} {v[k]:.2f}" for k in ("own first action", "approach mean",
                                       "rewarded-phase mean", "pi(s0)"))
              + f"; rewarded-phase above own first action at {v['share_rewarded_above_own']:.0%}")
        for r in report["policy"]["tasks"][task]:
            print(f"policy {task:11s} seed {r['episode']}: success {r['success']}, hand-object "
                  f"{r['dist_start']:.3f} -> min {r['dist_min']:.3f} (step {r['dist_min_step']})"
                  f" -> {r['dist_end']:.3f}; first-20 mean action {r['mean_action_first20']}")
        print(f"data   {task:11s} solved episodes' mean action: approach "
              f"{report['data'][task]['approach_mean_action']}, around the first success "
              f"{report['data'][task]['rewarded_mean_action']}")
        for r in report["data"][task]["shown"]:
            print(f"data   {task:11s} ep {r['episode']}: first success at {r['first_success']}, "
                  f"hand-object {r['dist_start']:.3f} -> min {r['dist_min']:.3f} (step "
                  f"{r['dist_min_step']}); first-20 mean action {r['mean_action_first20']}")
    if args.out:
        args.out.write_text(json.dumps(report, indent=1) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
