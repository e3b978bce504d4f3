"""Tables and a plot from the JSONL logs of bench/diagnostics/cql_screen.py.

    .venv/bin/python bench/diagnostics/cql_report.py [--names a,b] [--plot docs/diagnostics/cql-doordrawer.png]

Prints, per run: success per task at every evaluated checkpoint (successes / episodes), and at
every diagnostic point the demo-task probes (door-close = task 1, drawer-open = task 2):
Q(s, a_demo) - Q(s, pi(s)) at the demo start states (mean, share of states where the demo action
is rated higher, mean |a_demo - pi(s)|), the same over all demo rows, and mean Q over steps 0-49
of the demo episodes against their discounted return (in-episode / with the time-limit tail).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DATA_DIR = ROOT / "docs" / "diagnostics" / "data"
TASKS = ("door-open", "door-close", "drawer-open", "drawer-close")
SHORT = {"door-open": "DO", "door-close": "DC", "drawer-open": "WO", "drawer-close": "WC"}


def load(name: str) -> list[dict]:
    path = DATA_DIR / f"{name}.jsonl"
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def runs() -> list[str]:
    out = []
    for p in sorted(DATA_DIR.glob("*.jsonl"), key=lambda p: p.stat().st_mtime):
        recs = [json.loads(x) for x in p.read_text().splitlines() if x.strip()]
        if recs and recs[0].get("event") == "start":
            out.append(p.stem)
    return out


def describe(start: dict) -> str:
    o = dict(start["overrides"])
    o.pop("critic_matmul_dtype", None)
    parts = [f"{k}={v}" for k, v in o.items()]
    if start.get("reward_shift"):
        s, c = start["reward_shift"]
        parts.append(f"reward=(r-{s:g})*{c:g}")
    return f"{start['method']} seed {start['seed']}: " + (", ".join(parts) or "cpu config")


def table(name: str) -> str:
    recs = load(name)
    start = recs[0]
    lines = [f"### {name}", "", describe(start) + f" (float32 critic, {start['cpu']})", ""]
    lines += ["| updates | " + " | ".join(TASKS) + " |", "|---|" + "---|" * len(TASKS)]
    for r in recs:
        if r["event"] == "eval":
            cells = [f"{sum(r['success'][t])}/{len(r['success'][t])}" for t in TASKS]
            lines.append(f"| {r['step']:,} | " + " | ".join(cells) + " |")
    lines += ["", "| updates | upd/s | Q data | alpha' | entropy | "
              "DC start: dQ, demo>pi, dist | WO start: dQ, demo>pi, dist | "
              "DC all rows: dQ, demo>pi | WO all rows: dQ, demo>pi | "
              "DC Q(0-49) vs return (in-ep / +tail) | WO Q(0-49) vs return |",
              "|---|" + "---|" * 10]
    for r in recs:
        if r["event"] != "diag":
            continue
        tr, pr = r["train"], r["probe"]
        ap = tr.get("critic/alpha_prime")
        cells = [f"{r['step']:,}", f"{r['updates_per_s']:.1f}", f"{tr['critic/q_mean']:.1f}",
                 f"{ap:.3g}" if ap is not None else "-", f"{tr['actor/entropy']:.2f}"]
        for t in ("1", "2"):
            c = pr[t]["contrast_start"]
            cells.append(f"{c['diff_mean']:+.2f}, {c['demo_higher']:.0%}, {c['action_dist']:.2f}")
        for t in ("1", "2"):
            c = pr[t]["contrast_all"]
            cells.append(f"{c['diff_mean']:+.2f}, {c['demo_higher']:.0%}")
        for t in ("1", "2"):
            q = pr[t]["q_first50"]
            cells.append(f"{q['q_mean']:.1f} vs {q['ret_trunc']:.1f} / {q['ret_boot']:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    end = [r for r in recs if r["event"] in ("done", "stopped")]
    if end:
        lines += ["", f"{end[-1]['event']} at {end[-1]['step']:,} updates"]
    return "\n".join(lines) + "\n"


def plot(names: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(16, 3.6), sharey=True)
    for name in names:
        recs = [r for r in load(name) if r["event"] == "eval"]
        steps = [r["step"] for r in recs]
        for ax, t in zip(axes, TASKS, strict=True):
            ax.plot(steps, [100 * r["rate"][t] for r in recs], marker="o", label=name)
    for ax, t in zip(axes, TASKS, strict=True):
        ax.set_title(t)
        ax.set_xlabel("updates")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("success % (10 episodes)")
    axes[-1].legend(fontsize=7, loc="center right")
    fig.suptitle("door/drawer, seed 0, CQL settings screen (bench/diagnostics/cql_screen.py)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--names", default=None, help="comma-separated run names (default: all)")
    ap.add_argument("--plot", type=Path, default=None, help="write a success-vs-updates PNG")
    args = ap.parse_args()
    names = args.names.split(",") if args.names else runs()
    for n in names:
        print(table(n))
    if args.plot:
        plot(names, args.plot)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
