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


def _mean_and_episodes(coll: Collection, suite: str, method: str, task: str
                       ) -> tuple[float | None, tuple[int, ...], int]:
    rates = {seed: s[task] for seed, s in coll.seed_scores(suite, method).items() if task in s}
    episodes = sum(s.episodes for s in coll.scores
                   if (s.suite, s.method, s.task) == (suite, method, task) and s.scored)
    if not rates:
        return None, (), 0
    return sum(rates.values()) / len(rates), tuple(sorted(rates)), episodes


def compare(reproduced: Collection, reference: Collection) -> list[CellComparison]:
    """Every cell of either collection, side by side (same profile), sorted."""
    if reproduced.profile != reference.profile:
        raise ValueError(f"cannot compare profile {reproduced.profile!r} with "
                         f"{reference.profile!r}")
    cells = sorted({(s.suite, s.method, s.task) for c in (reproduced, reference)
                    for s in c.scores})
    out = []
    for suite, method, task in cells:
        ours, our_seeds, n_ours = _mean_and_episodes(reproduced, suite, method, task)
        ref, ref_seeds, n_ref = _mean_and_episodes(reference, suite, method, task)
        n = max(1, min(x for x in (n_ours, n_ref) if x) if (n_ours or n_ref) else 1)
        pooled = [x for x in (ours, ref) if x is not None]
        p = sum(pooled) / len(pooled) if pooled else 0.0
        tol = max(1.96 * math.sqrt(2 * p * (1 - p) / n), 1.0 / n)
        out.append(CellComparison(suite, method, task, ours, ref, (our_seeds, ref_seeds),
                                  n_ours or n_ref, tol))
    return out


def render(cells: list[CellComparison], profile: str, reproduced_root: Path,
           reference_root: Path, reused: list[str] | None = None) -> str:
    """The comparison as Markdown: a summary line, then one row per cell."""
    counts: dict[str, int] = {}
    for c in cells:
        counts[c.verdict] = counts.get(c.verdict, 0) + 1
    pct = lambda x: "-" if x is None else f"{100 * x:.1f}"  # noqa: E731
    lines = [
        f"### Reproduction at profile `{profile}` against the committed results", "",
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
          reference_root: Path, reused: list[str] | None = None) -> Path:
    """Write the comparison to ``out/<profile>/comparison.md`` (atomically); its path."""
    path = Path(out) / profile / COMPARISON
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, render(cells, profile, reproduced_root, reference_root, reused))
    return path
