"""A reproduction against the committed results: per cell, both numbers and a verdict.

`make reproduce-tables` retrains into a fresh results folder and renders its tables; this
renderer then sets each (suite, method, task) cell of the reproduction beside the same cell of
the committed (reference) results, both from the score layer: the mean over seeds of each seed's
success rate over the scored checkpoints and evaluation episodes.

A cell is **identical** when both means are equal (same code, seeds and machine give the same
bytes), **reproduced** when they differ by no more than the tolerance, and **differs** otherwise.
The tolerance is the 95% half-width for the difference of two success rates measured on the same
number of episodes, ``1.96 sqrt(2 p (1 - p) / n)`` with p the pooled rate and n the scored
episodes of one side (seeds x scored checkpoints x evaluation episodes), and at least one
episode's worth, ``1 / n``: it says how far two correct runs of the protocol can land apart by
evaluation noise alone. Training noise across machines (float rounding changes a trajectory) is
not in it, so a cell that differs is a finding to look at, not proof of a bug.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from benchmark.files import write_atomic
from benchmark.tables.scores import Collection

#: Written beside a reproduction's tables.
COMPARISON = "comparison.md"


@dataclass(frozen=True)
class Slice:
    """Some cells of the committed results that a reproduction retrains: suite, methods, seeds."""

    profile: str
    suite: str
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    why: str


#: `make reproduce-tables`' default: the cheapest committed `cpu` cells that learn, chosen from
#: the measured run times of the committed results (median wall time, 2-core AMD EPYC, two runs
#: side by side): door/drawer BC (12.8 min a run; 36-51% of its episodes succeed) and Random
#: (0.5 min; 3-4%, the floor every method is compared against), seed 0 of each, one per core.
#: The data (doordrawer/multitask-v1) are regenerated first where no copy is cached (~6 min of
#: one core, measured by its manifest's generation time; split over the workers).
QUICK = Slice("cpu", "doordrawer", ("bc", "random"), (0,),
              "the cheapest committed cpu cells that learn: door/drawer BC and Random, seed 0")


@dataclass(frozen=True)
class CellComparison:
    """One (suite, method, task) cell in both collections.

    Attributes:
        suite, method, task: The cell.
        reproduced, reference: Mean success rate over seeds (None: no scored seed there).
        seeds: Seeds scored on each side (reproduced, reference).
        episodes: Scored episodes of one side (seeds x scored checkpoints x episodes).
        tolerance: Largest difference counted as reproduced (module docstring).
    """

    suite: str
    method: str
    task: str
    reproduced: float | None
    reference: float | None
    seeds: tuple[tuple[int, ...], tuple[int, ...]]
    episodes: int
    tolerance: float

    @property
    def verdict(self) -> str:
        """``identical``, ``reproduced``, ``differs``, ``not reproduced`` or ``no reference``."""
        if self.reference is None:
            return "no reference"
        if self.reproduced is None:
            return "not reproduced"
        if self.reproduced == self.reference:
            return "identical"
        close = abs(self.reproduced - self.reference) <= self.tolerance
        return "reproduced" if close else "differs"


def _mean_and_episodes(coll: Collection, suite: str, method: str, task: str,
                       seeds: tuple[int, ...] | None = None
                       ) -> tuple[float | None, tuple[int, ...], int]:
    rates = {seed: s[task] for seed, s in coll.seed_scores(suite, method).items()
             if task in s and (seeds is None or seed in seeds)}
    episodes = sum(s.episodes for s in coll.scores
                   if (s.suite, s.method, s.task) == (suite, method, task) and s.scored
                   and (seeds is None or s.seed in seeds))
    if not rates:
        return None, (), 0
    return sum(rates.values()) / len(rates), tuple(sorted(rates)), episodes


def compare(reproduced: Collection, reference: Collection, only: Slice | None = None
            ) -> list[CellComparison]:
    """Every cell of either collection, side by side (same profile), sorted.

    With `only`, the cells of that slice, each side over the slice's seeds alone (so seed 0
    retrained is held against the committed seed 0, not the mean of three seeds).
    """
    if reproduced.profile != reference.profile:
        raise ValueError(f"cannot compare profile {reproduced.profile!r} with "
                         f"{reference.profile!r}")
    cells = sorted({(s.suite, s.method, s.task) for c in (reproduced, reference)
                    for s in c.scores
                    if only is None or (s.suite == only.suite and s.method in only.methods)})
    seeds = only.seeds if only is not None else None
    out = []
    for suite, method, task in cells:
        ours, our_seeds, n_ours = _mean_and_episodes(reproduced, suite, method, task, seeds)
        ref, ref_seeds, n_ref = _mean_and_episodes(reference, suite, method, task, seeds)
        n = max(1, min(x for x in (n_ours, n_ref) if x) if (n_ours or n_ref) else 1)
        pooled = [x for x in (ours, ref) if x is not None]
        p = sum(pooled) / len(pooled) if pooled else 0.0
        tol = max(1.96 * math.sqrt(2 * p * (1 - p) / n), 1.0 / n)
        out.append(CellComparison(suite, method, task, ours, ref, (our_seeds, ref_seeds),
                                  n_ours or n_ref, tol))
    return out


def lead(cells: list[CellComparison], profile: str, only: Slice | None = None) -> str:
    """What was reproduced, in one paragraph, and what the full profiles would add."""
    held = [c for c in cells if c.reproduced is not None and c.reference is not None]
    agree = [c for c in held if c.verdict in ("identical", "reproduced")]
    learned = [c for c in agree if c.reference]
    what = (f"{only.why} ({only.suite}: {', '.join(only.methods)}; seed(s) "
            f"{', '.join(map(str, only.seeds))})" if only is not None
            else f"every cell the paper tables need at `{profile}`")
    text = (f"**{len(agree)} of {len(held)} cells reproduced** within evaluation noise "
            f"({sum(c.verdict == 'identical' for c in held)} identical), {len(learned)} of them "
            f"above zero; retrained from scratch: {what}.")
    if only is not None:
        text += (" The full `cpu` profile (`make reproduce-tables PROFILE=cpu`) retrains every "
                 "cell of the committed cpu tables, hours on 2 cores; `PROFILE=paper` runs the "
                 "papers' settings and needs GPUs; `PROFILE=smoke` checks the plumbing only "
                 "(its numbers mean nothing).")
    return text


def render(cells: list[CellComparison], profile: str, reproduced_root: Path,
           reference_root: Path, reused: list[str] | None = None,
           only: Slice | None = None) -> str:
    """The comparison as Markdown: what was reproduced, a summary line, one row per cell."""
    counts: dict[str, int] = {}
    for c in cells:
        counts[c.verdict] = counts.get(c.verdict, 0) + 1
    pct = lambda x: "-" if x is None else f"{100 * x:.1f}"  # noqa: E731
    lines = [
        f"### Reproduction at profile `{profile}` against the committed results", "",
        lead(cells, profile, only), "",
        f"Reproduced: `{reproduced_root}`; reference: `{reference_root}`. Success rate in %, "
        "mean over seeds of the scored checkpoints (the tables' cells). Tolerance: the 95% "
        "half-width of a difference of two success rates on this many episodes (evaluation "
        "noise only; benchmark/tables/compare.py).", "",
        "Summary: " + ", ".join(f"{n} {v}" for v, n in sorted(counts.items())) + ".", "",
    ]
    if reused:
        lines += [f"Reused finished runs (not retrained here): {len(reused)}: "
                  + ", ".join(reused) + ".", ""]
    lines += ["| suite | method | task | reproduced | committed | difference | tolerance | "
              "verdict |", "|---|---|---|---|---|---|---|---|"]
    for c in cells:
        diff = ("-" if c.reproduced is None or c.reference is None
                else f"{100 * (c.reproduced - c.reference):+.1f}")
        lines.append(f"| {c.suite} | {c.method} | {c.task} | {pct(c.reproduced)} "
                     f"(seeds {','.join(map(str, c.seeds[0])) or '-'}) | {pct(c.reference)} "
                     f"(seeds {','.join(map(str, c.seeds[1])) or '-'}) | {diff} | "
                     f"{100 * c.tolerance:.1f} | {c.verdict} |")
    return "\n".join(lines) + "\n"


def write(cells: list[CellComparison], out: Path, profile: str, reproduced_root: Path,
          reference_root: Path, reused: list[str] | None = None,
          only: Slice | None = None) -> Path:
    """Write the comparison to ``out/<profile>/comparison.md`` (atomically); its path."""
    path = Path(out) / profile / COMPARISON
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, render(cells, profile, reproduced_root, reference_root, reused, only))
    return path
