"""Tables and a plot from the JSONL logs of experiments/diagnostics/cql_screen.py.

    .venv/bin/python experiments/diagnostics/cql_report.py [--names a,b] \
        [--plot docs/diagnostics/cql-doordrawer.png]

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


def load(name: str, data_dir: Path = DATA_DIR) -> list[dict]:
    """Records of one run; a repeated (event, step) keeps its first record (a run resumed, or
    started twice by mistake, writes the same deterministic record again)."""
    path = data_dir / f"{name}.jsonl"
    if not path.exists():
        raise SystemExit(f"{path}: no such log")
    out, seen = [], set()
    for n, x in enumerate(path.read_text().splitlines(), 1):
        if not x.strip():
            continue
        try:
            r = json.loads(x)
        except json.JSONDecodeError as e:
            raise SystemExit(f"{path}:{n}: not JSON ({e})") from None
        key = (r.get("event"), r.get("step"))
        if key in seen:
            continue
        seen.add(key)
        out.append(r)
    return out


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


def critic_tables(diags: list[dict]) -> list[str]:
    """The critic diagnostics per diagnostic point (two tables)."""
    lines = ["", "| updates | upd/s | Q data | alpha' | entropy | "
              "DC start: dQ, demo>pi, dist | WO start: dQ, demo>pi, dist | "
              "DC all rows: dQ, demo>pi | WO all rows: dQ, demo>pi | "
              "DC Q(0-49) vs return (in-ep / +tail) | WO Q(0-49) vs return |",
              "|---|" + "---|" * 10]
    for r in diags:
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
    lines += ["", "| updates | Q data | Q policy samples | Q uniform samples | CQL gap | TD loss |"
              " entropy coef |", "|---|---|---|---|---|---|---|"]
    for r in diags:
        tr = r["train"]
        lines.append(f"| {r['step']:,} | {tr['critic/q_mean']:.1f} | {tr['critic/q_pi_mean']:.1f}"
                     f" | {tr['critic/q_random_mean']:.1f} | {tr['critic/cql_gap']:.2f} | "
                     f"{tr['critic/td_loss']:.2f} | {tr['alpha/entropy_coef']:.2f} |")
    return lines


def table(name: str) -> str:
    recs = load(name)
    start = recs[0]
    kind = "no critic" if start["method"] == "bc" else "float32 critic"
    lines = [f"### {name}", "", describe(start) + f" ({kind}, {start['cpu']})", ""]
    lines += ["| updates | " + " | ".join(TASKS) + " |", "|---|" + "---|" * len(TASKS)]
    for r in recs:
        if r["event"] == "eval":
            cells = [f"{sum(r['success'][t])}/{len(r['success'][t])}" for t in TASKS]
            lines.append(f"| {r['step']:,} | " + " | ".join(cells) + " |")
    diags = [r for r in recs if r["event"] == "diag" and r["probe"]]  # BC: no critic, no probe
    if diags:
        lines += critic_tables(diags)
    end = [r for r in recs if r["event"] in ("done", "stopped")]
    if end:
        lines += ["", f"{end[-1]['event']} at {end[-1]['step']:,} updates"]
    return "\n".join(lines) + "\n"


def plot(names: list[str], path: Path) -> None:
    """Row 1: success per task (lines offset by 1.5 points per run so equal ones stay visible).
    Row 2: the demo-task probes per diagnostic point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(17, 7))
    for i, name in enumerate(names):
        recs = load(name)
        ev = [r for r in recs if r["event"] == "eval"]
        dg = [r for r in recs if r["event"] == "diag" and r["probe"]]
        off = 1.5 * (i - (len(names) - 1) / 2)
        for ax, t in zip(axes[0], TASKS, strict=True):
            ax.plot([r["step"] for r in ev], [100 * r["rate"][t] + off for r in ev],
                    marker="o", label=name)
        x = [r["step"] for r in dg]
        for ax, t in zip(axes[1][:2], ("1", "2"), strict=True):
            ax.plot(x, [r["probe"][t]["contrast_start"]["diff_mean"] for r in dg], marker=".",
                    label=name)
        for ax, t in zip(axes[1][2:], ("1", "2"), strict=True):
            ln = ax.plot(x, [r["probe"][t]["q_first50"]["q_mean"] for r in dg], marker=".",
                         label=name)
            if dg:
                ax.axhline(dg[0]["probe"][t]["q_first50"]["ret_trunc"], ls="--", lw=0.8,
                           color=ln[0].get_color())
    for ax, t in zip(axes[0], TASKS, strict=True):
        ax.set_title(f"{t}: success")
        ax.set_ylim(-8, 108)
        ax.set_ylabel("% of 10 episodes")
    titles = ["door-close demo starts: Q(s,a_demo) - Q(s,pi(s))",
              "drawer-open demo starts: Q(s,a_demo) - Q(s,pi(s))",
              "door-close demos: mean Q steps 0-49 (dashed: return)",
              "drawer-open demos: mean Q steps 0-49 (dashed: return)"]
    for ax, title in zip(axes[1], titles, strict=True):
        ax.set_title(title, fontsize=9)
    for ax in axes[1][:2]:
        ax.axhline(0, color="k", lw=0.6)
    for ax in axes.flat:
        ax.set_xlabel("updates")
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7)
    seeds = sorted({r.get("seed", 0) for n in names for r in load(n) if r.get("event") == "start"})
    fig.suptitle(f"door/drawer seed {', '.join(map(str, seeds))}: CQL settings screen "
                 "(experiments/diagnostics/cql_screen.py); "
                 "returns use each run's own reward (shifted runs: (r-0.5)*4)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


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
