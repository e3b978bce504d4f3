"""Success per checkpoint, and chosen train scalars, of `curve.py` logs: one PNG.

    .venv/bin/python experiments/diagnostics/plot_curves.py A.jsonl B.jsonl ... --out curves.png \\
        [--scalars critic/c_data_mean,critic/c_success_mean,critic/w_mean] [--title TEXT]

Row 1: the success rate of each log's task(s) at every evaluation (lines offset by 1 point per
log so equal ones stay visible); row 2: one panel per scalar (the mean over the updates since the
previous evaluation, as `curve.py` writes it). A label is the log's file name without
``curve-``, ``.jsonl`` and the prefix all the logs share (named in the title of row 1). A
repeated step (a resumed log) keeps its first record.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from cql_report import load  # this folder is on sys.path when a script here runs

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark.files import write_atomic  # noqa: E402


def evaluations(path: Path) -> list[dict]:
    """The log's eval records in step order (read as `cql_report.load` reads a log)."""
    evals = sorted((r for r in load(path.stem, path.parent) if r.get("event") == "eval"),
                   key=lambda r: r["step"])
    if not evals:
        raise SystemExit(f"{path}: no evaluation records (is it a curve.py log?)")
    return evals


def plot(paths: list[Path], out: Path, scalars: list[str], title: str | None = None) -> None:
    """Write the PNG of the module docstring to `out` (atomically)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    cols = max(1, len(scalars))
    fig = plt.figure(figsize=(4.5 * cols, 7))
    grid = fig.add_gridspec(2, cols)
    top = fig.add_subplot(grid[0, :])
    panels = [fig.add_subplot(grid[1, j]) for j in range(len(scalars))]
    labels = [p.stem.removeprefix("curve-") for p in paths]
    common = os.path.commonprefix(labels) if len(labels) > 1 else ""
    for i, path in enumerate(paths):
        ev = evaluations(path)
        label = labels[i][len(common):].lstrip("-") or "(no setting)"
        off = i - (len(paths) - 1) / 2
        x = [r["step"] for r in ev]
        for task in ev[0]["success"]:
            rate = [100 * sum(r["success"][task]) / len(r["success"][task]) + off for r in ev]
            top.plot(x, rate, marker=".", label=label if len(ev[0]["success"]) == 1
                     else f"{label}: {task}")
        for ax, key in zip(panels, scalars, strict=True):
            ax.plot(x, [r["train"].get(key, float("nan")) for r in ev], label=label)
    top.set_title(f"success (% of the evaluation's episodes){': ' + common if common else ''}"
                  " (lines offset by a point each to stay apart)")
    top.set_ylim(-5, 105)
    top.legend(fontsize=8, loc="upper left")
    for ax, key in zip(panels, scalars, strict=True):
        ax.set_title(key, fontsize=9)
        ax.set_yscale("log" if key.endswith("w_mean") else "linear")
    for ax in [top, *panels]:
        ax.set_xlabel("updates")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1000:g}k" if v else "0"))
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    write_atomic(out, buf.getvalue())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("curves", type=Path, nargs="+", help="curve.py JSONL logs")
    ap.add_argument("--out", type=Path, required=True, help="the PNG to write")
    ap.add_argument("--scalars", default="critic/c_data_mean,critic/c_success_mean,critic/w_mean",
                    help="comma-separated train scalars, one panel each")
    ap.add_argument("--title", default=None)
    args = ap.parse_args()
    plot(args.curves, args.out, [s for s in args.scalars.split(",") if s], args.title)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
