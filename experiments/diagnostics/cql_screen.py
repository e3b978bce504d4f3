"""Screen CQL settings on door/drawer: success per checkpoint plus the critic diagnostics.

(``--method bc`` gives BC's success per checkpoint beside them: no critic, no probe; ``--set``
then overrides BC's own Config fields.)

Issue 11 part 2. At the cpu profile every CQL method scored 0% on door-open, door-close and
drawer-open. This script trains ONE method (default No Sharing, seed 0) through the normal agent
factory with a modified CQL config, built as

    base = benchmark.agent.run_config(method, "doordrawer", "cpu")
    cfg  = dataclasses.replace(base, cql=dataclasses.replace(base.cql, **overrides))

and, like the runner (same seeding, same sample/update loop), evaluates it every ``--eval-every``
updates with `benchmark.evaluate.evaluate_protocol` under the cpu protocol (10 episodes per task
unless ``--episodes``). Every ``--diag-every`` updates it logs the diagnostics that tell "value not
propagated yet" from "no action contrast", on the demo tasks' own rows (door-close = task 1,
drawer-open = task 2; labeled view, so those rows carry their own task's indicator):

- ``contrast_start``: Q(s, a_demo) - Q(s, pi(s)) at the first state of every demo episode
  (min over critics, pi(s) = tanh(mean), actions in the learner's [-1, 1] space), with the share
  of states where the demo action is rated higher and the mean L2 distance |a_demo - pi(s)|;
- ``contrast_all``: the same over every row of the demo episodes;
- ``q_first50``: mean Q(s_t, a_t) over steps 0..49 of the (all successful) demo episodes against
  their discounted return inside the 200-step episode (``ret_trunc``) and that return plus the
  tail gamma^(T-t) r_T / (1 - gamma) the backup sees past the time limit if the last reward
  persists (``ret_boot``; the data are not terminated at success, paper Sec. 5).

Reward scaling/shift is not a CQL Config field; ``--reward-shift SHIFT,SCALE`` wraps the agent's
reward source as r' = (r - SHIFT) * SCALE (AntMaze CQL: 0.5,4), and the returns above use r'.

Output: one JSON line per event in ``docs/diagnostics/data/<name>.jsonl`` (``start``, ``diag``,
``eval``, ``done``/``stopped``), appended as they happen. Resumable: the agent, optimizer and RNG
states are saved to ``runs/diagnostics/<name>.pt`` at every diagnostic point and a rerun with the
same name continues from there. Create ``docs/diagnostics/data/<name>.stop`` to stop a run at its
next diagnostic point (a dead configuration).

Single run:
    .venv/bin/python experiments/diagnostics/cql_screen.py --name lag5 --set lagrange=true \\
        --set cql_alpha=5 --set lagrange_threshold=5 --steps 20000
Queue (runs the entries of a JSON list one after another, re-reading the file between runs, so
entries can be appended while it works; entries whose JSONL says stopped, or done at >= their
steps, are skipped; raising an entry's steps continues it from its checkpoint):
    nohup nice .venv/bin/python experiments/diagnostics/cql_screen.py \
        --queue experiments/diagnostics/queue.json &
    entry: {"name": "...", "method": "no-sharing", "set": {"lagrange": true}, "steps": 20000,
            "reward_shift": [0.5, 4.0], "seed": 0, "episodes": 10,
            "dataset": "doordrawer/multitask-v2"}  (default: the cpu protocol's dataset)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import random
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]
# The code under test: this checkout, or a frozen copy of a commit (RL_CODE=/path, e.g. made
# with `git archive HEAD | tar -x -C /path`) so edits to the checkout cannot change a screen.
CODE = Path(os.environ.get("RL_CODE", ROOT))
sys.path.insert(0, str(CODE))

from benchmark import protocol as protocol_mod  # noqa: E402
from benchmark.agent import AgentSpec, config_to_dict, load_method, run_config  # noqa: E402
from benchmark.evaluate import evaluate_protocol, make_env  # noqa: E402
from benchmark.runner import checkpoints  # noqa: E402
from benchmark.runner.loop import load_data  # noqa: E402

DATA_DIR = ROOT / "docs" / "diagnostics" / "data"
CKPT_DIR = ROOT / "runs" / "diagnostics"
METHODS = {n: f"baselines.{n.replace('-', '_')}:make" for n in
           ("no-sharing", "uds", "cuds", "cds", "sharing-all", "bc")}  # module:factory
DEMO_TASKS = (1, 2)  # door-close, drawer-open: the limited-demonstration tasks


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def parse_value(text: str) -> Any:
    """JSON literal if it parses (true, 5, 1e-4, null), else the string."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


class Log:
    def __init__(self, path: Path):
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)

    def records(self) -> list[dict]:
        if not self.path.exists():
            return []
        return [json.loads(x) for x in self.path.read_text().splitlines() if x.strip()]

    def write(self, rec: dict) -> None:
        rec = {"time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **rec}
        with self.path.open("a") as f:
            f.write(json.dumps(rec) + "\n")
        print(json.dumps(rec)[:400], flush=True)


class DemoProbe:
    """Fixed probe sets from the demo tasks' own rows, evaluated with the current critics."""

    def __init__(self, data: Any, agent: Any, discount: float, shift: tuple[float, float] | None):
        self.discount = discount
        self.sets: dict[int, dict[str, np.ndarray]] = {}
        rewards = np.asarray(data.rewards, np.float64)
        if shift is not None:
            rewards = (rewards - shift[0]) * shift[1]
        for t in DEMO_TASKS:
            rows = np.flatnonzero(np.asarray(data.task_ids) == t)
            eps = np.asarray(data.episode_ids)[rows]
            starts, first50, ret_trunc, ret_boot = [], [], [], []
            for e in np.unique(eps):
                r_ep = rows[eps == e]  # data rows of one episode, in time order (checked below)
                if len(r_ep) > 1 and not np.allclose(data.next_observations[r_ep[0]],
                                                     data.observations[r_ep[1]]):
                    raise RuntimeError("episode rows are not in time order")
                rew = rewards[r_ep]
                n = len(rew)
                g = np.zeros(n)
                acc = 0.0
                for i in range(n - 1, -1, -1):
                    acc = rew[i] + discount * acc
                    g[i] = acc
                tail = discount ** (n - np.arange(n)) * rew[-1] / (1.0 - discount)
                k = min(50, n)
                starts.append(r_ep[0])
                first50.append(r_ep[:k])
                ret_trunc.append(g[:k])
                ret_boot.append(g[:k] + tail[:k])
            self.sets[t] = {"start": np.array(starts), "all": rows,
                            "first50": np.concatenate(first50),
                            "ret_trunc": np.concatenate(ret_trunc),
                            "ret_boot": np.concatenate(ret_boot)}
        self.data, self.agent = data, agent

    def _norm(self, actions: np.ndarray) -> np.ndarray:
        return self.agent.actions.to_unit(actions).astype(np.float32)

    def _contrast(self, rows: np.ndarray) -> dict[str, float]:
        learner = self.agent.learner
        obs = self.data.observations[rows]
        a_demo = self._norm(self.data.actions[rows])
        a_pi = learner.act(obs)
        q_demo = learner.q_values(torch.from_numpy(obs), torch.from_numpy(a_demo)).numpy()
        q_pi = learner.q_values(torch.from_numpy(obs), torch.from_numpy(a_pi)).numpy()
        d = q_demo - q_pi
        return {"q_demo": float(q_demo.mean()), "q_pi": float(q_pi.mean()),
                "diff_mean": float(d.mean()), "demo_higher": float((d > 0).mean()),
                "action_dist": float(np.linalg.norm(a_demo - a_pi, axis=1).mean()),
                "n": int(len(rows))}

    def __call__(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        learner = self.agent.learner
        for t, s in self.sets.items():
            rows = s["first50"]
            q = learner.q_values(torch.from_numpy(self.data.observations[rows]),
                                 torch.from_numpy(self._norm(self.data.actions[rows]))).numpy()
            out[str(t)] = {
                "contrast_start": self._contrast(s["start"]),
                "contrast_all": self._contrast(s["all"]),
                "q_first50": {"q_mean": float(q.mean()),
                              "ret_trunc": float(s["ret_trunc"].mean()),
                              "ret_boot": float(s["ret_boot"].mean())},
            }
        return out


def finished(log: Log, steps: int) -> bool:
    """Stopped, or done at >= `steps` (a larger `steps` later extends a done run)."""
    recs = log.records()
    return any(r["event"] == "stopped" or (r["event"] == "done" and r["step"] >= steps)
               for r in recs)


def seed_all(seed: int) -> np.random.Generator:
    """As benchmark.runner.loop seeds a run."""
    random.seed(seed)
    torch.manual_seed(seed)
    return np.random.default_rng(np.random.SeedSequence([seed, 0x5EED]))


def run_one(entry: dict) -> None:
    name = entry["name"]
    method_name = entry.get("method", "no-sharing")
    seed = int(entry.get("seed", 0))
    steps = int(entry.get("steps", 20000))
    eval_every = int(entry.get("eval_every", 5000))
    diag_every = int(entry.get("diag_every", 2500))
    shift = entry.get("reward_shift")
    shift = tuple(float(x) for x in shift) if shift else None
    # JSON lists are the config's tuples (hidden_dims), so a resumed state's config matches.
    overrides = {k: tuple(v) if isinstance(v, list) else v for k, v in entry.get("set", {}).items()}
    m = load_method(METHODS.get(method_name, method_name))
    base = run_config(m, "doordrawer", "cpu")
    critic = hasattr(base, "cql")  # BC (a learning curve beside the CQL family's) has none
    if critic:
        overrides.setdefault("critic_matmul_dtype", entry.get("dtype", "float32"))
    log = Log(DATA_DIR / f"{name}.jsonl")
    stop_file = DATA_DIR / f"{name}.stop"
    if finished(log, steps):
        print(f"{name}: already finished", flush=True)
        return

    torch.set_num_threads(int(entry.get("threads", 1)))
    try:  # as the runner does (benchmark.processes): reuse the update's large buffers
        from benchmark.processes import keep_freed_memory
        keep_freed_memory()
    except ImportError:  # a frozen copy of older code
        pass
    p = protocol_mod.get("doordrawer", "cpu")
    if entry.get("dataset"):  # another version of the suite's data (e.g. multitask-v2)
        p = dataclasses.replace(p, dataset_id=entry["dataset"])
    if entry.get("episodes"):
        p = dataclasses.replace(p, eval_episodes=int(entry["episodes"]))
    cfg = (dataclasses.replace(base, cql=dataclasses.replace(base.cql, **overrides)) if critic
           else dataclasses.replace(base, **overrides))
    data = load_data(m, p, None)[0]
    env = make_env(p)
    rng = seed_all(seed)
    env.action_space.seed(seed)
    agent = m(cfg, AgentSpec("doordrawer", p.tasks, None, env.observation_space,
                             env.action_space, data, None, seed))
    if shift is not None:
        original = agent.reward_source.rewards

        def shifted(batch: dict, _f=original, _s=shift) -> np.ndarray:
            return ((_f(batch) - _s[0]) * _s[1]).astype(np.float32)

        agent.reward_source.rewards = shifted
    if critic:
        probe_data = data if method_name == "no-sharing" else load_data(
            load_method(METHODS["no-sharing"]), p, None)[0]  # the demo tasks' own labeled rows
        probe: Any = DemoProbe(probe_data, agent, cfg.cql.discount, shift)
    else:
        def probe() -> dict:
            return {}

    ckpt = CKPT_DIR / f"{name}.pt"
    step, elapsed = 0, 0.0
    if ckpt.exists():
        state = checkpoints.load(ckpt)
        if critic:
            _add_new_default_fields(state["agent"], cfg.cql)
        agent.load_state_dict(state["agent"])
        rng.bit_generator.state = state["np_rng"]
        torch.set_rng_state(state["torch_rng"])
        random.setstate(state["py_random"])
        step, elapsed = state["step"], state["elapsed"]
        log.write({"event": "resume", "name": name, "step": step})
    else:
        log.write({"event": "start", "name": name, "method": method_name, "seed": seed,
                   "steps": steps, "eval_every": eval_every, "diag_every": diag_every,
                   "eval_episodes": p.eval_episodes, "dataset": p.dataset_id,
                   "overrides": overrides,
                   "reward_shift": shift, "config": config_to_dict(cfg),
                   "cpu": cpu_model(), "torch": torch.__version__, "code": str(CODE),
                   "commit": (CODE / "COMMIT").read_text().strip()
                   if (CODE / "COMMIT").exists() else None,
                   "threads": torch.get_num_threads()})

    train_s = 0.0
    while step < steps:
        target = min(steps, (step // diag_every + 1) * diag_every)
        sums: dict[str, float] = {}
        t0 = time.perf_counter()
        for _ in range(target - step):
            for k, v in agent.update(agent.sample(rng)).items():
                sums[k] = sums.get(k, 0.0) + float(v)
        dt = time.perf_counter() - t0
        n = target - step
        step, train_s = target, train_s + dt
        elapsed += dt
        t1 = time.perf_counter()
        rec = {"event": "diag", "name": name, "step": step, "updates_per_s": n / dt,
               "train": {k: v / n for k, v in sums.items()}, "probe": probe()}
        log.write(rec)
        if step % eval_every == 0 or step == steps:
            outcomes = evaluate_protocol(agent.act, env, p, list(p.tasks))
            log.write({"event": "eval", "name": name, "step": step,
                       "success": {t: [bool(o.success) for o in outs]
                                   for t, outs in outcomes.items()},
                       "rate": {t: float(np.mean([o.success for o in outs]))
                                for t, outs in outcomes.items()},
                       "eval_s": time.perf_counter() - t1})
        checkpoints.save(ckpt, {"agent": agent.state_dict(), "np_rng": rng.bit_generator.state,
                                "torch_rng": torch.get_rng_state(),
                                "py_random": random.getstate(), "step": step,
                                "elapsed": elapsed})
        if stop_file.exists():
            log.write({"event": "stopped", "name": name, "step": step})
            return
    log.write({"event": "done", "name": name, "step": step, "train_s": elapsed})


def _add_new_default_fields(state: Any, cql: Any) -> None:
    """Give a checkpoint's saved CQL config the fields added to `Config` since, at their defaults.

    (The ``encoder`` field and the encoder's state came after the first screens; a field whose
    current value is its default changes nothing, so such a checkpoint is the same training.)
    """
    defaults = {f.name: f.default for f in dataclasses.fields(cql)}
    if "critic" in state and "encoder" not in state and cql.encoder == "identity":
        state["encoder"] = {}  # the identity encoder has no parameters
    for key, value in state.items():
        if key == "config" and isinstance(value, dict) and "hidden_dims" in value:
            for name, default in defaults.items():
                if name not in value and getattr(cql, name) == default:
                    value[name] = default
        elif isinstance(value, dict):
            _add_new_default_fields(value, cql)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--queue", type=Path, help="JSON list of entries to run in order")
    ap.add_argument("--name", help="run name (JSONL and checkpoint file names)")
    ap.add_argument("--method", default="no-sharing")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--eval-every", type=int, default=5000)
    ap.add_argument("--diag-every", type=int, default=2500)
    ap.add_argument("--episodes", type=int, default=None,
                    help="evaluation episodes per task (default: the cpu protocol's, 10)")
    ap.add_argument("--dtype", default="float32", help="critic_matmul_dtype (float32|bfloat16)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="CQL Config override, JSON value (repeatable): --set cql_alpha=5")
    ap.add_argument("--reward-shift", default=None, metavar="SHIFT,SCALE",
                    help="train on r' = (r - SHIFT) * SCALE, e.g. 0.5,4 (AntMaze CQL)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    if args.queue:
        while True:
            entries = json.loads(args.queue.read_text())
            todo = [e for e in entries
                    if not (DATA_DIR / f"{e['name']}.stop").exists()
                    and not finished(Log(DATA_DIR / f"{e['name']}.jsonl"),
                                     int(e.get("steps", 20000)))]
            if not todo:
                print("queue empty", flush=True)
                return
            run_one(todo[0])
    if not args.name:
        ap.error("--name (or --queue) is required")
    entry = {"name": args.name, "method": args.method, "seed": args.seed, "steps": args.steps,
             "eval_every": args.eval_every, "diag_every": args.diag_every,
             "episodes": args.episodes, "dtype": args.dtype, "threads": args.threads,
             "set": dict((kv.split("=", 1)[0], parse_value(kv.split("=", 1)[1]))
                         for kv in args.set),
             "reward_shift": [float(x) for x in args.reward_shift.split(",")]
             if args.reward_shift else None}
    run_one(entry)


if __name__ == "__main__":
    main()
