"""Render the paper tables from result files: Markdown, LaTeX and learning-curve PNGs.

Every number is recomputed from the raw per-episode successes in the result files of ONE profile
(tables never mix profiles). A cell reads ``ours [low, high] (paper)``: ours is the mean over
training seeds of each seed's success rate over the scored checkpoints x evaluation episodes, with
its `benchmark.stats.INTERVAL_METHOD` interval; aggregate columns average the tasks within each
seed first.
A cell that cannot be filled says why. `aggregates.md` adds IQM and probability of improvement
(rliable, stratified bootstrap) per suite.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmark import paths, stats
from benchmark import protocol as protocol_mod
from benchmark.agent import load_method, methods
from benchmark.configs import values_of
from benchmark.files import write_atomic
from benchmark.numerics import label as numerics_label
from benchmark.results import RESULTS_ROOT
from benchmark.tables.findings import FINDINGS, Comparison, Finding, compare, compare_level
from benchmark.tables.scores import Collection, collect
from benchmark.tables.specs import NOT_YET, TABLES, UNAVAILABLE, Column, TableSpec

TABLES_ROOT = paths.tables_root()
PAPER_VALUES = Path(__file__).with_name("paper_values.toml")

NOT_RUN = "not run at this profile"
NOT_IMPLEMENTED = "method not yet implemented"
STALE = "stale results (protocol or config changed): rerun"
#: Written beside the tables, listing each result file `benchmark.results.check` rejected.
REJECTED = "rejected.md"


def paper_values() -> dict:
    """The published numbers (``paper_values.toml``)."""
    return tomllib.loads(PAPER_VALUES.read_text())


def column_samples(coll: Collection, col: Column,
                   method: str) -> tuple[stats.Counts, tuple[int, ...], int] | str:
    """A cell's scored outcomes, their seeds and the protocol's seed count, or why not."""
    if col.suite in UNAVAILABLE:
        return UNAVAILABLE[col.suite]
    if col.suite not in protocol_mod.suites():
        return NOT_YET
    if method not in methods() and (col.suite, method) not in coll.runs:
        return NOT_IMPLEMENTED
    if (col.suite, method) in coll.stale and (col.suite, method) not in coll.runs:
        return STALE
    if not coll.seed_counts(col.suite, method):
        return NOT_RUN
    p = protocol_mod.get(col.suite, coll.profile)
    tasks = (col.task,) if col.task is not None else p.tasks
    got = coll.counts(col.suite, method, tasks)
    if got is None:
        # A task whose only results are stale (a rerun under way) says so, not "not run".
        stale = any((col.suite, method, t) in coll.stale_tasks
                    for t in coll.lacking(col.suite, method, tasks))
        return STALE if stale else NOT_RUN
    return (*got, len(p.seeds))


def _num(v: float, unit: str = "percent") -> str:
    """A success rate (a fraction) as shown: in percent, one decimal, everywhere (issue 48)."""
    if math.isnan(v):
        return "n/a"
    return f"{100 * v:.1f}"


def _paper(value: object, unit: str) -> str:
    """A published value in percent; `unit` is how the paper prints it (fractions: x100)."""
    if value is None:
        return "-"
    scale = 100.0 if unit == "fraction" else 1.0
    if isinstance(value, list):
        mean, ci = value
        return f"{scale * mean:.1f} ± {scale * ci:.1f}"
    return f"{scale * value:.1f}"


@dataclass(frozen=True)
class Cell:
    """One table cell, as every renderer (Markdown, LaTeX, the site) shows it.

    Attributes:
        suite, method: Whose results fill it.
        task: The task, or None for the mean over the suite's tasks (per seed).
        unit: How it is shown: always ``"percent"`` (one unit on every page, issue 48).
        ours: Mean over seeds with its `stats.INTERVAL_METHOD` interval, or None.
        reason: Why `ours` is None (not run, stale, ...), else None.
        paper: The published value in percent (x100 where the paper prints fractions), or "-".
        seeds: The seeds that have a score for this cell (empty when `ours` is None).
        expected: The protocol's number of seeds (0 when the suite has no protocol).
    """

    suite: str
    method: str
    task: str | None
    unit: str
    ours: stats.Interval | None
    reason: str | None
    paper: str
    seeds: tuple[int, ...] = ()
    expected: int = 0

    @property
    def interval_text(self) -> str:
        """``mean [low, high]`` in the table's unit, or the reason there is no score."""
        if self.ours is None:
            return str(self.reason)
        ci, unit = self.ours, self.unit
        if not ci.bounded:  # one seed
            return f"{_num(ci.value, unit)} (no interval)"
        return f"{_num(ci.value, unit)} [{_num(ci.low, unit)}, {_num(ci.high, unit)}]"

    @property
    def missing_seeds(self) -> str:
        """``" [k/n seeds]"`` when fewer seeds than the protocol's have a score, else ``""``."""
        if self.ours is None or len(self.seeds) >= self.expected:
            return ""
        return f" [{len(self.seeds)}/{self.expected} seeds]"

    @property
    def text(self) -> str:
        """``ours [CI] (paper) [k/n seeds]``, or ``<reason> (paper)``: the Markdown/LaTeX cell."""
        return f"{self.interval_text} ({self.paper}){self.missing_seeds}"


def cell(coll: Collection, spec: TableSpec, col: Column, method: str, paper: dict) -> Cell:
    """The cell of `method` in column `col` of table `spec` (`paper`: `paper_values`)."""
    ref = _paper(paper.get(spec.id, {}).get(method, {}).get(col.key), spec.unit)
    got = column_samples(coll, col, method)
    base = {"suite": col.suite, "method": method, "task": col.task, "unit": "percent",
            "paper": ref}
    if isinstance(got, str):
        return Cell(**base, ours=None, reason=got)
    counts, seeds, expected = got
    return Cell(**base, ours=stats.interval(counts), reason=None, seeds=seeds,
                expected=expected)


def cell_text(coll: Collection, spec: TableSpec, col: Column, method: str, paper: dict) -> str:
    """``ours ± CI (paper)``, or ``<reason> (paper)``."""
    return cell(coll, spec, col, method, paper).text


Row = tuple[str, list[Cell]]


def table_cells(coll: Collection, spec: TableSpec, paper: dict) -> tuple[list[str], list[Row]]:
    """(header, [(row label, cells)]) of a table in its paper's orientation."""
    if spec.methods_as_rows:
        header = ["Method", *[c.label for c in spec.columns]]
        rows = [(label, [cell(coll, spec, c, m, paper) for c in spec.columns])
                for m, label in spec.methods]
    else:
        header = ["Task", *[label for _, label in spec.methods]]
        rows = [(c.label, [cell(coll, spec, c, m, paper) for m, _ in spec.methods])
                for c in spec.columns]
    return header, rows


def table_grid(coll: Collection, spec: TableSpec, paper: dict) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of a table in its paper's orientation, as text."""
    header, rows = table_cells(coll, spec, paper)
    return header, [[label, *[c.text for c in cells]] for label, cells in rows]


def to_markdown(title: str, header: list[str], rows: list[list[str]], note: str) -> str:
    """A Markdown table with a heading and a note."""
    lines = [f"### {title}", "", "| " + " | ".join(header) + " |",
             "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join([*lines, "", note, ""])


def _tex(s: str) -> str:
    s = s.replace("\\", "\\textbackslash{}")
    for ch in "&%$#_{}":
        s = s.replace(ch, "\\" + ch)
    return s.replace("±", "$\\pm$").replace("`", "")


def to_latex(title: str, header: list[str], rows: list[list[str]], note: str) -> str:
    """A LaTeX ``table`` environment (booktabs)."""
    spec = "l" + "c" * (len(header) - 1)
    body = [" & ".join(_tex(x) for x in header) + r" \\", r"\midrule"]
    body += [" & ".join(_tex(x) for x in r) + r" \\" for r in rows]
    return "\n".join([
        r"\begin{table}[t]", r"\centering", r"\scriptsize", rf"\begin{{tabular}}{{{spec}}}",
        r"\toprule", *body, r"\bottomrule", r"\end{tabular}",
        rf"\caption{{{_tex(title)}. {_tex(note)}}}", r"\end{table}", "",
    ])


#: What a reader must know about a suite's cells at a profile beyond the numbers: where its
#: results stand and why (issue 44). Shown under every table with a column of that suite.
SUITE_NOTES = {
    ("antmaze-medium", "cpu"): (
        "AntMaze at `cpu`: the data-sharing family's 24 medium-v2 results trained their critics "
        "in bfloat16 and are stale (only RCE's, float32, count), and had stayed at the floor. "
        "They are not rerun until a screen of No Sharing shows "
        "learning (the rule, written before any curve: both of seeds 0 and 1 at least 20% at "
        "one length of at most 200k updates; settings in order: no BC warm-up, then steadier "
        "data), docs/diagnostics/antmaze.md. No setting has been screened yet, so no sweep."),
    ("antmaze-large", "cpu"): (
        "AntMaze large at `cpu`: not run; it follows medium's screen "
        "(docs/diagnostics/antmaze.md)."),
}


def _note(spec: TableSpec, profile: str) -> str:
    unit = "success rate in %" + (" (the paper prints fractions; its values here x100)"
                                  if spec.unit == "fraction" else "")
    settings = " ".join(setting(suite, profile, [m for m, _ in spec.methods])
                        for suite in dict.fromkeys(c.suite for c in spec.columns))
    return (f"Profile `{profile}`. Cells: ours, mean over seeds [{stats.INTERVAL_METHOD}] "
            f"(paper: {spec.paper}, as published: mean ± its 95% CI); {unit}. "
            "Scores use the final checkpoints fixed by the protocol, never the best one."
            + (f" {settings}" if settings else "")
            + "".join(f" {SUITE_NOTES[suite, profile]}"
                      for suite in dict.fromkeys(c.suite for c in spec.columns)
                      if (suite, profile) in SUITE_NOTES))


def setting(suite: str, profile: str, method_names: list[str]) -> str:
    """``"multimodal here: state observations, 50,000 updates, networks 2x256; paper: ..."``.

    What a table's numbers were trained with beside what the paper trained with (the suite's
    paper profile), from the protocols and the methods' configs; "" for a suite that has no
    protocol at `profile`.
    """
    try:
        here = protocol_mod.get(suite, profile)
    except KeyError:
        return ""
    installed = methods()

    def describe(p: protocol_mod.Protocol) -> str:
        sizes = sorted({"x".join(map(str, dims)) for m in method_names if m in installed
                        for dims in values_of(_config_dict(m, suite, p.profile), "hidden_dims")})
        obs = "image observations" if p.images else "state observations"
        return (f"{obs}, {p.train_steps:,} updates"
                + (f", networks {' / '.join(sizes)}" if sizes else ""))

    text = f"{suite} at `{profile}`: {describe(here)}"
    if profile != "paper":
        try:
            text += f"; the paper: {describe(protocol_mod.get(suite, 'paper'))}"
        except KeyError:
            pass
    return text + "."


def _config_dict(method: str, suite: str, profile: str) -> dict:
    """The config `method` trains with on `suite` at `profile`, as a dict."""
    from benchmark.agent import config_to_dict, run_config

    return config_to_dict(run_config(load_method(method), suite, profile))


def provenance(coll: Collection, pairs: list[tuple[str, str]]) -> str:
    """Which seeds, code and dataset versions produced the (suite, method) cells of a table."""
    lines = []
    for suite, method in pairs:
        runs = coll.runs.get((suite, method), [])
        if not runs:
            continue
        seeds = ",".join(str(k) for k in sorted({r.seed for r in runs}))
        code = ", ".join(sorted({r.code_version for r in runs}))
        data = ", ".join(sorted({f"{d.id}@{d.sha256[:12]}" for r in runs for d in r.datasets}))
        diverged = ", ".join(f"seed {r.seed} at step {r.diverged_at}"
                             for r in sorted(runs, key=lambda r: r.seed) if r.diverged_at)
        numerics = ", ".join(sorted({numerics_label(r) for r in runs}))
        apart = "; ".join(f"set apart as {name} (seeds {','.join(map(str, seeds))})"
                          for name, seeds in coll.apart.get((suite, method), {}).items())
        lines.append(f"- {suite}/{method}: seeds {seeds}; {numerics} matmuls; code {code}; "
                     f"data {data}"
                     + (f"; DIVERGED (non-finite losses): {diverged}" if diverged else "")
                     + (f"; {apart}" if apart else ""))
    return "\n".join(["Produced by:", *lines]) if lines else ""


@dataclass(frozen=True)
class AggregateRow:
    """IQM and probability of improvement of one method of one suite (`aggregate_rows`).

    Attributes:
        suite: The suite.
        method: The method.
        seeds: Seeds (rows of the score matrix).
        iqm: rliable's interquartile mean with its stratified-bootstrap 95% interval.
        reference: The method `p_improvement` compares with.
        p_improvement: P(method > reference) with its interval; None for the reference itself.
    """

    suite: str
    method: str
    seeds: int
    iqm: stats.Interval
    reference: str
    p_improvement: stats.Interval | None


def aggregate_rows(coll: Collection) -> list[AggregateRow]:
    """Per suite and method: IQM and P(improvement) over No Sharing (else BC, else random)."""
    rows = []
    for suite in sorted({s for s, _ in coll.runs}):
        mats = {m: x for (s, m) in coll.runs if s == suite
                if (x := coll.suite_scores(suite, m)) is not None}
        if not mats:
            continue
        ref = next((r for r in ("no-sharing", "bc", "random") if r in mats), sorted(mats)[0])
        for m, x in sorted(mats.items()):
            poi = None if m == ref else stats.probability_of_improvement(x, mats[ref], reps=1000)
            rows.append(AggregateRow(suite, m, len(x), stats.iqm(x, reps=1000), ref, poi))
    return rows


AGGREGATES_NOTE = ("IQM and probability of improvement from rliable (stratified bootstrap, 95% "
                   "CIs) over the (seeds x tasks) score matrix of each method.")


def aggregates_markdown(coll: Collection) -> str:
    """`aggregate_rows` as Markdown, one table per suite."""
    out = [f"## Aggregate statistics (profile `{coll.profile}`)", "", AGGREGATES_NOTE, ""]
    rows = aggregate_rows(coll)
    for suite in dict.fromkeys(r.suite for r in rows):
        mine = [r for r in rows if r.suite == suite]
        out += [f"### {suite}", "",
                f"| Method | seeds | IQM [95% CI] | P(method > {mine[0].reference}) [95% CI] |",
                "|---|---|---|---|"]
        for r in mine:
            poi = "-" if r.p_improvement is None else r.p_improvement.text()
            out.append(f"| {r.method} | {r.seeds} | {r.iqm.text()} | {poi} |")
        out.append("")
    return "\n".join(out)


@dataclass(frozen=True)
class FindingRow:
    """One of the papers' findings checked on one profile's results (`finding_rows`).

    Attributes:
        finding: The claim.
        comparison: Our evidence; None when a method has no results (`missing`).
        missing: The methods without results, each with the finding's tasks it lacks where it
            has results on some of them ("oril (missing drawer-open, plate-slide [stale])").
        published: The published averages and their difference, or "-" where not published.
        note: How this profile's run of the claim differs from the paper's beyond its input
            (its methods' `Method.on_states` at a state profile), or "".
    """

    finding: Finding
    comparison: Comparison | None
    missing: tuple[str, ...]
    published: str
    note: str = ""

    @property
    def missing_text(self) -> str:
        """The "no results for ..." cell, naming what is missing."""
        return f"no results for {', '.join(self.missing)}"


def finding_rows(coll: Collection, paper: dict,
                 findings: tuple[Finding, ...] = FINDINGS) -> list[FindingRow]:
    """Each finding with our comparison (`findings.compare`) and the paper's difference."""
    rows = []
    installed = methods()
    for f in findings:
        published = _published(f, paper)
        xa = coll.counts(f.suite, f.a, f.tasks)
        if f.level is not None:
            missing = () if xa is not None else (_gap(coll, f, f.a),)
            c = None if xa is None else compare_level(xa[0], f.level, f.relation, f.margin)
        else:
            xb = coll.counts(f.suite, f.b, f.tasks)
            missing = tuple(_gap(coll, f, m) for m, x in ((f.a, xa), (f.b, xb)) if x is None)
            c = (None if xa is None or xb is None
                 else compare(xa[0], xb[0], f.relation, f.margin))
        note = ("" if protocol_mod.get(f.suite, coll.profile).images
                else _on_states(f, installed))
        rows.append(FindingRow(f, c, missing, published, note))
    return rows


def _on_states(f: Finding, installed: dict[str, str]) -> str:
    """What `f`'s `installed` methods do differently on states (`Method.on_states`), joined."""
    return "; ".join(n for n in (load_method(m).on_states for m in (f.a, f.b)
                                 if m in installed) if n)


def _gap(coll: Collection, f: Finding, method: str) -> str:
    """`method`, with what it lacks for `f`: the tasks without results, which of them are stale."""
    need = f.tasks or protocol_mod.get(f.suite, coll.profile).tasks
    if not coll.seed_scores(f.suite, method):
        return f"{method} (stale results: rerun)" if (f.suite, method) in coll.stale else method
    lacking = coll.lacking(f.suite, method, need)
    if not lacking:
        return f"{method} (no seed has every task)"
    return f"{method} (missing " + ", ".join(
        t + (" [stale]" if (f.suite, method, t) in coll.stale_tasks else "") for t in lacking) + ")"


def _published(f: Finding, paper: dict) -> str:
    """The published averages of a finding's two sides and their difference, or "-"."""
    table = paper.get(f.paper_table, {})

    def value(method: str) -> float | None:
        cols = f.tasks or (f.paper_column,)
        vs = [table.get(method, {}).get(c) for c in cols]
        if any(v is None for v in vs):
            return None
        return f.paper_percent * float(np.mean([v[0] if isinstance(v, list) else v for v in vs]))

    va = value(f.a)
    vb = f.level if f.level is not None else value(f.b)
    return "-" if va is None or vb is None else f"{va:.1f} vs {vb:.1f} ({va - vb:+.1f})"


def findings_note(profile: str) -> str:
    """What the findings table shows, and, at the smoke profile, that it means nothing."""
    return ("Difference of the average success (a - b, percentage points) with its "
            f"{stats.INTERVAL_METHOD}, rliable P(a > b), and the verdict the interval allows "
            "(benchmark/tables/findings.py); against a level (\"near zero\": 10%, \"strong\": "
            "50%, our reading of the paper's words) the interval of a - level. A finding on some "
            "tasks averages those tasks. Paper: the difference of the published averages."
            + (" Smoke results check the plumbing only: these verdicts mean nothing."
               if profile == "smoke" else ""))


def findings_markdown(coll: Collection, paper: dict) -> str:
    """The papers' comparisons (`findings.FINDINGS`) checked on this profile's results."""
    out = [f"## The papers' findings, checked (profile `{coll.profile}`)", "",
           findings_note(coll.profile), "",
           "| Finding | a vs b (ours, %) | a - b [95% CI] | P(a > b) | seeds | verdict | paper |",
           "|---|---|---|---|---|---|---|"]
    for r in finding_rows(coll, paper):
        label = f"{r.finding.claim} ({r.finding.source})"
        if r.note:
            label += f". At this profile: {r.note}"
        c = r.comparison
        if c is None:
            out.append(f"| {label} | {r.missing_text} | | | | | "
                       f"{r.published} |")
            continue
        diff = stats.Interval(c.diff, c.low, c.high).text(signed=True, digits=1)
        out.append(f"| {label} | {c.mean_a:.1f} vs {c.mean_b:.1f} | {diff} | "
                   f"{c.p_improvement.text()} | "
                   f"{c.seeds_text} | {c.verdict} | {r.published} |")
    return "\n".join(out)


def leaderboard_cells(coll: Collection, suite: str) -> tuple[list[str], list[Row]]:
    """Every method with results on `suite` (papers' methods or not): tasks + average cells."""
    p = protocol_mod.get(suite, coll.profile)
    cols = [Column(t, t, suite, t) for t in p.tasks] + [Column("average", "average", suite, None)]
    spec = TableSpec(id=f"leaderboard_{suite}", title="", paper="-", unit="percent",
                     methods=(), columns=tuple(cols), methods_as_rows=True)
    header = ["Method", *[c.label for c in cols]]
    rows = [(m, [cell(coll, spec, c, m, {}) for c in cols]) for s, m in sorted(coll.runs)
            if s == suite]
    return header, rows


def leaderboard_grid(coll: Collection, suite: str) -> tuple[list[str], list[list[str]]]:
    """`leaderboard_cells` as text (no paper values: most methods have none)."""
    header, rows = leaderboard_cells(coll, suite)
    return header, [[m, *[c.interval_text + c.missing_seeds for c in cells]] for m, cells in rows]


def render(profile: str, results_root: Path = RESULTS_ROOT, out_root: Path = TABLES_ROOT,
           curves: bool = True) -> list[Path]:
    """Render every paper table (and per-suite leaderboards, aggregates, curves) of `profile`.

    Returns:
        The files written under ``out_root/<profile>/``.
    """
    coll = collect(results_root, profile, strict=False)
    paper = paper_values()
    out_dir = Path(out_root) / profile
    out_dir.mkdir(parents=True, exist_ok=True)
    written, index = [], [f"# Rewardless tables (profile `{profile}`)", ""]
    for spec in TABLES:
        header, rows = table_grid(coll, spec, paper)
        title, note = f"{spec.paper}: {spec.title}", _note(spec, profile)
        suites = sorted({c.suite for c in spec.columns})
        made_by = provenance(coll, [(su, m) for su in suites for m, _ in spec.methods])
        md = to_markdown(title, header, rows, f"{note}\n\n{made_by}" if made_by else note)
        for ext, text in (("md", md), ("tex", to_latex(title, header, rows, note))):
            path = out_dir / f"{spec.id}.{ext}"
            write_atomic(path, text)
            written.append(path)
        index.append(md)
    for suite in sorted({s for s, _ in coll.runs}):
        header, rows = leaderboard_grid(coll, suite)
        title = f"Leaderboard: {suite}"
        note = (f"Profile `{profile}`. Success rate in %, mean over seeds "
                f"[{stats.INTERVAL_METHOD}].")
        made_by = provenance(coll, [(su, m) for su, m in sorted(coll.runs) if su == suite])
        md = to_markdown(title, header, rows, f"{note}\n\n{made_by}" if made_by else note)
        for ext, text in (("md", md), ("tex", to_latex(title, header, rows, note))):
            path = out_dir / f"leaderboard_{suite}.{ext}"
            write_atomic(path, text)
            written.append(path)
        index.append(md)
        if curves:
            from benchmark.tables.curves import plot_suite

            written.append(plot_suite(coll, suite, out_dir / f"curves_{suite}.png"))
    agg = aggregates_markdown(coll)
    write_atomic(out_dir / "aggregates.md", agg + "\n")
    written.append(out_dir / "aggregates.md")
    index.append(agg)
    found = findings_markdown(coll, paper)
    write_atomic(out_dir / "findings.md", found + "\n")
    written.append(out_dir / "findings.md")
    index.append(found)
    rejected = out_dir / REJECTED
    if coll.rejected:  # one bad file names itself and blocks nothing else
        lines = [f"- `{path}`: " + "; ".join(map(str, problems))
                 for path, problems in sorted(coll.rejected.items())]
        text = "\n".join(["## Rejected result files (not scored)", "", *lines, ""])
        write_atomic(rejected, text)
        written.append(rejected)
        index.append(text)
    else:
        rejected.unlink(missing_ok=True)
    strips = sorted(out_dir.glob("filmstrip_*.png"))  # made by `rewardless filmstrip`, kept
    if strips:
        index.append("\n".join(["## Filmstrips (best and worst evaluation episode per task)", "",
                                *(f"- [{p.stem}]({p.name})" for p in strips), ""]))
    write_atomic(out_dir / "index.md", "\n".join(index) + "\n")
    written.append(out_dir / "index.md")
    # A suite without valid results any more (e.g. all stale after a protocol change) must not
    # keep its old leaderboard and curves beside the new tables.
    for old in [*out_dir.glob("leaderboard_*.*"), *out_dir.glob("curves_*.png")]:
        if old not in written:
            old.unlink()
    return written
