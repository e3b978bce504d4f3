"""How close each task's data come to the evaluation start states of the demo tasks (issue 11).

UDS and CUDS can only give the critic an action contrast at a state if some shared (relabeled,
reward 0) rows lie near it. This measures, for the evaluation start states of door-close and
drawer-open (the protocol's reset seeds), the L2 distance on the 39-d state (no task one-hot) to
the nearest row of each task's data in a door/drawer dataset (default doordrawer/multitask-v1),
and how many rows lie within 0.05 and 0.1, median over the 10 start states. Writes
docs/diagnostics/data/coverage.json (v1) or coverage-<version>.json.

    MUJOCO_GL=egl .venv/bin/python experiments/diagnostics/coverage.py \
        [--dataset doordrawer/multitask-v2]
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

from benchmark import protocol  # noqa: E402
from benchmark.data import load, views  # noqa: E402
from benchmark.evaluate import make_env  # noqa: E402
from benchmark.provenance import hardware  # noqa: E402

STATE_DIM = 39  # the Meta-World state before the task one-hot


def main() -> None:
    """Measure and print the table; write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--dataset", default="doordrawer/multitask-v1")
    dataset = parser.parse_args().dataset
    data = load(dataset, view=views.oracle())
    states = torch.tensor(np.asarray(data.observations)[:, :STATE_DIM])
    task_ids = np.asarray(data.task_ids)
    p = protocol.get("doordrawer", "cpu")
    env = make_env(p)
    out = {"dataset": dataset, "metric": "L2 on the 39-d state",
           "cpu": hardware()["cpu"], "starts": {}}
    for task in ("door-close", "drawer-open"):
        starts = torch.tensor(np.array([env.reset(seed=int(s), options={"task": task})[0]
                                        [:STATE_DIM] for s in p.eval_seeds]))
        dist = torch.cdist(starts, states)
        rows = {}
        for k, name in enumerate(p.tasks):
            dk = dist[:, torch.from_numpy(task_ids == k)]
            rows[name] = {"rows": int((task_ids == k).sum()),
                          "nearest_median": float(dk.min(1).values.median()),
                          "within_0.05_median": float((dk < 0.05).sum(1).float().median()),
                          "within_0.1_median": float((dk < 0.1).sum(1).float().median())}
        out["starts"][task] = rows
        print(f"evaluation starts of {task}:")
        for name, r in rows.items():
            print(f"  {name:13s} {r['rows']:7d} rows  nearest {r['nearest_median']:.3f}  "
                  f"within 0.05: {r['within_0.05_median']:.0f}  within 0.1: "
                  f"{r['within_0.1_median']:.0f}")
    version = dataset.rpartition("-")[2]
    name = "coverage.json" if version == "v1" else f"coverage-{version}.json"
    path = ROOT / "docs" / "diagnostics" / "data" / name
    path.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
