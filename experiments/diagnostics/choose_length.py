"""Choose a profile's length from measured curves: the shortest at which final scores are stable.

    .venv/bin/python experiments/diagnostics/choose_length.py \\
        --group no-sharing=ns-std,ns-std-s1 --group cuds=cuds-std,cuds-std-s1 \\
        [--scored 3] [--every 5000] [--tol 15] [--lookahead 20000] [--json out.json] \\
        [--data docs/diagnostics/data] [--rule] [--plot out.png]

Issue 11 asks for "the shortest length at which the scores of the final checkpoints are stable",
scored as the protocol scores (the final ``--scored`` checkpoints, 10 episodes per task each).
Inputs are the JSONL logs of `cql_screen.py` or `curve.py` (``docs/diagnostics/data/<name>.jsonl``;
any record with ``step`` and ``success: {task: [bool, ...]}``); a group is one method's runs, one
per seed.

For a group g, task t and candidate length L (a multiple of ``--every``), S_g,t(L) is the mean
over the group's runs of the success rate (percent) over the checkpoints L - (scored-1)*every, ...,
L: what the protocol would report at length L. L is *stable* when, for every later L' up to the
end of the shortest curve, |S_g,t(L') - S_g,t(L)| <= ``--tol`` for every group and task, and at
least ``--lookahead`` updates of curve follow L (a length at the end of a curve is stable only
trivially). ``--after N`` admits only lengths whose scored checkpoints all come after update N
(AntMaze's 40k behaviour-cloning warm-up). The chosen length is the shortest stable L. The
tolerance is a choice: with 3 checkpoints x 10 episodes per seed, a rate near 50% has a
standard error of ~9 points per seed (binomial), ~6.5 over 2 seeds, so 15 points is a little
over 2 standard errors.

Prints the matrix of max deviations (per group, over its tasks) for every candidate L and the
choice; ``--json`` writes the same numbers.

``--rule [NAME]`` applies a rule fixed before its curves were in. ``doordrawer`` (the default
of a bare ``--rule``; issue 11, docs/diagnostics/cql-doordrawer.md): the first of (1) the final
3 at 15 points, (2) the final 5 at 15, (3) the final 5 at 20 that finds a stable length; else
(4) the longest candidate length with the final 5 scored, its deviation stated. ``multimodal``
(issue 12, docs/diagnostics/ceborl-multimodal.md): (1) the final 5 at 15, (2) the final 5 at 20,
else (3) the longest candidate. ``antmaze`` (issue 14, docs/diagnostics/antmaze.md): door/
drawer's steps. A rule ignores ``--scored`` and ``--tol`` and records the step taken
(``rule_step``) beside the numbers of that step.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from cql_report import DATA_DIR, load  # this folder is on sys.path when a script here runs

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark.files import atomic_file, write_atomic  # noqa: E402


def success_by_step(name: str, data_dir: Path = DATA_DIR) -> dict[int, dict[str, list[bool]]]:
    """step -> {task: successes} of one log (read as `cql_report.load` reads it)."""
    return {int(r["step"]): r["success"] for r in load(name, data_dir)
            if "success" in r and "step" in r}


def scores(curves: list[dict[int, dict[str, list[bool]]]], every: int, scored: int,
           lengths: list[int]) -> dict[str, dict[int, float]]:
    """task -> {L: S(L)}: the mean over runs of the success rate over the final `scored`
    checkpoints at length L."""
    tasks = list(curves[0][min(curves[0])])  # the suite's order, as the logs write it
    out: dict[str, dict[int, float]] = {t: {} for t in tasks}
    for t in tasks:
        for L in lengths:
            steps = [L - k * every for k in range(scored)]
            per_run = [100.0 * np.mean([s for st in steps for s in c[st][t]]) for c in curves]
            out[t][L] = float(np.mean(per_run))
    return out


RULES = {
    "doordrawer": ((3, 15.0), (5, 15.0), (5, 20.0)),
    "multimodal": ((5, 15.0), (5, 20.0)),
    "antmaze": ((3, 15.0), (5, 15.0), (5, 20.0)),
}
"""The rules fixed before their curves were in: (scored checkpoints, tolerance) tried in order,
then the longest candidate; see ``--rule``. ``doordrawer``: issue 11's
(docs/diagnostics/cql-doordrawer.md); ``multimodal``: issue 12's, the final 5 scored as the
example-based paper does (docs/diagnostics/ceborl-multimodal.md); ``antmaze``: issue 14's, door/
drawer's steps on the AntMaze curves (docs/diagnostics/antmaze.md)."""


def analyse(groups: dict[str, list[dict[int, dict[str, list[bool]]]]], args: argparse.Namespace,
            end: int) -> tuple[list[int], dict, dict, list[int], list[int]]:
    """All, candidate and stable lengths, scores and max deviations at the scoring of `args`."""
    lengths = list(range(args.every * args.scored, end + 1, args.every))
    for name, cs in groups.items():
        for c in cs:
            missing = [L for L in lengths if L not in c]
            if missing:
                raise SystemExit(f"group {name}: a run has no evaluation at {missing[:5]}")
    table = {name: scores(cs, args.every, args.scored, lengths) for name, cs in groups.items()}
    # deviation[g][L] = max over tasks and L' >= L of |S(L') - S(L)|
    deviation = {g: {L: max(abs(s[t][L2] - s[t][L]) for t in s for L2 in lengths if L2 >= L)
                     for L in lengths} for g, s in table.items()}
    # A candidate's scored window lies wholly after --after updates (a warm-up the method's own
    # objective does not yet train: scoring it would score the warm-up).
    candidates = [L for L in lengths if end - L >= args.lookahead
                  and L - (args.scored - 1) * args.every > args.after]
    stable = [L for L in candidates if all(deviation[g][L] <= args.tol for g in deviation)]
    return lengths, table, deviation, candidates, stable


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--group", action="append", required=True, metavar="NAME=RUN,RUN",
                    help="one method's runs (one per seed), repeatable")
    ap.add_argument("--every", type=int, default=5000, help="checkpoint spacing (updates)")
    ap.add_argument("--scored", type=int, default=3, help="final checkpoints scored")
    ap.add_argument("--tol", type=float, default=15.0, help="stability tolerance (points)")
    ap.add_argument("--lookahead", type=int, default=20000,
                    help="updates of curve that must follow a stable length")
    ap.add_argument("--after", type=int, default=0, metavar="N",
                    help="candidates' scored checkpoints all come after update N (a warm-up)")
    ap.add_argument("--json", type=Path, help="write the matrix and the choice here")
    ap.add_argument("--data", type=Path, default=DATA_DIR, help="folder of the JSONL logs")
    ap.add_argument("--rule", nargs="?", const="doordrawer", choices=sorted(RULES),
                    help="apply a fixed rule (module doc; alone: door/drawer's, issue 11's)")
    ap.add_argument("--plot", type=Path, help="write a PNG of S(L) per task, one line per group")
    args = ap.parse_args()

    run_names: dict[str, list[str]] = {}
    for g in args.group:
        name, _, runs = g.partition("=")
        if not runs:
            ap.error(f"--group {g!r}: expected NAME=RUN[,RUN...]")
        run_names[name] = runs.split(",")
    groups = {name: [success_by_step(r, args.data) for r in runs]
              for name, runs in run_names.items()}
    end = min(max(c) for cs in groups.values() for c in cs)
    steps = RULES[args.rule] if args.rule else ((args.scored, args.tol),)
    for step, (args.scored, args.tol) in enumerate(steps, 1):  # noqa: B007 - read after it
        lengths, table, deviation, candidates, stable = analyse(groups, args, end)
        if stable:
            break
    else:
        step = len(steps) + 1  # no step finds a stable length
    # The rule's step 4: the longest candidate, with the last step's scoring.
    chosen = stable[0] if stable else (candidates[-1] if args.rule and candidates else None)
    rule_step = step if args.rule else None

    print(f"curves end at {end:,} updates; scored: final {args.scored} checkpoints, every "
          f"{args.every:,}; tolerance {args.tol:g} points; lookahead {args.lookahead:,}\n")
    print("| length | " + " | ".join(f"{g} max dev" for g in groups) + " | stable |")
    print("|---|" + "---|" * (len(groups) + 1))
    for L in lengths:
        mark = "yes" if L in stable else ("-" if L not in candidates else "no")
        print(f"| {L:,} | " + " | ".join(f"{deviation[g][L]:.1f}" for g in groups)
              + f" | {mark} |")
    print("\nS(L) per group and task (percent, mean over runs):")
    for g, s in table.items():
        for t, row in s.items():
            print(f"  {g:14s} {t:14s} " + " ".join(f"{row[L]:5.1f}" for L in lengths))
    if rule_step:
        print(f"\nrule step {rule_step}: " + (
            f"stable at the final {args.scored}, {args.tol:g} points" if stable else
            "no step finds a stable length; the longest candidate, max deviation "
            + ", ".join(f"{g} {deviation[g][chosen]:.1f}" for g in deviation) if chosen else
            "no candidate length (curves too short)"))
    print(f"\nchosen length: {chosen:,}" if chosen else "\nno stable length within these curves")
    if args.json:
        out = {"groups": run_names, "every": args.every, "scored": args.scored, "tol": args.tol,
               "lookahead": args.lookahead, "after": args.after, "end": end, "scores": table,
               "deviation": deviation, "stable": stable, "chosen": chosen,
               "rule_step": rule_step}
        write_atomic(args.json, json.dumps(out, indent=1) + "\n")
    if args.plot:
        plot(table, lengths, chosen, args, run_names)


def plot(table: dict[str, dict[str, dict[int, float]]], lengths: list[int], chosen: int | None,
         args: argparse.Namespace, run_names: dict[str, list[str]]) -> None:
    """S(L) per task, one line per group: what the rule reads. At the chosen length a band of
    +- the tolerance around each group's score shows where its later scores had to stay."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(next(iter(table.values())))
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.6), squeeze=False)
    for ax, t in zip(axes[0], tasks, strict=True):
        for g, s in table.items():
            ln = ax.plot(lengths, [s[t][L] for L in lengths], marker=".", label=g)
            if chosen:
                y = s[t][chosen]
                ax.fill_between([chosen, lengths[-1]], y - args.tol, y + args.tol,
                                color=ln[0].get_color(), alpha=0.12, lw=0)
        if chosen:
            ax.axvline(chosen, color="k", ls="--", lw=0.8)
        ax.set_title(t)
        ax.set_ylim(-5, 105)
        ax.set_xlabel("length L (updates)")
    axes[0][0].set_ylabel(f"S(L): final {args.scored} checkpoints, % (mean over runs)")
    axes[0][-1].legend(fontsize=8)
    seeds = ", ".join(f"{g}: {len(r)} run{'s' * (len(r) > 1)}" for g, r in run_names.items())
    fig.suptitle(f"score at length L, final {args.scored} scored, tolerance {args.tol:g} points"
                 + (f"; chosen {chosen:,}" if chosen else "; no length chosen") + f" ({seeds})",
                 fontsize=10)
    fig.tight_layout()
    with atomic_file(args.plot) as f:
        fig.savefig(f, format="png", dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
