"""The leaderboard as a static site: HTML, CSS, JSON and a little vanilla JS, from the score layer.

`build` renders, for every profile that has results, one page per suite (a sortable per-task
leaderboard, learning curves as inline SVG, and the provenance of every run one click from each
cell), one page of the paper tables (ours beside the published values) and a JSON file of the
scores; an index links them. Numbers come from `benchmark.tables.scores.collect` and the cells
`benchmark.tables.render` computes for the Markdown tables; nothing here reads a result file.
Reference baselines (installed `rewardless.methods` entry points), outside submissions
(``leaderboard/submissions/<method>/``) and other outside methods run here are labelled
differently. Profiles are never mixed on a page, and every number says its profile.

The output references nothing outside itself (no CDN, no web fonts): it can be opened from disk.
It holds no time stamp, so the same results build the same bytes; it is written to a temporary
folder beside `out` and renamed into place, so a reader never sees half a site.
"""

from __future__ import annotations

import html
import importlib.resources
import json
import math
import os
import re
import shutil
import tempfile
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from benchmark import protocol as protocol_mod
from benchmark import stats
from benchmark.errors import RewardlessError
from benchmark.results import Problem, RunResult, result_path
from benchmark.tables.findings import FINDINGS, Finding
from benchmark.tables.render import (
    AGGREGATES_NOTE,
    NOT_RUN,
    STALE,
    Cell,
    aggregate_rows,
    finding_rows,
    findings_note,
    leaderboard_cells,
    paper_values,
    table_cells,
)
from benchmark.tables.scores import Collection, Source, collect
from benchmark.tables.specs import TABLES

#: What a method is, as the site labels it.
REFERENCE = "reference"
SUBMISSION = "submission"
OUTSIDE = "outside"
KIND_TEXT = {
    REFERENCE: "reference baseline (installed with rewardless)",
    SUBMISSION: "submission (leaderboard/submissions/, checked by rewardless submit check)",
    OUTSIDE: "outside method run with this checkout (not a submission)",
}

#: A file in every built site; a folder without it is never replaced by `build`.
MARKER = ".rewardless-site"

PROFILE_NOTES = {
    "smoke": "smoke checks the plumbing in minutes: its numbers mean nothing.",
    "cpu": "cpu: state-based, reduced training steps and (where configured) smaller networks.",
    "paper": "paper: the papers' settings.",
    "ci": "ci: the regression check's size (toy suite only): its numbers mean nothing.",
}

#: Line colours of the learning curves (colour-blind safe, Okabe-Ito then Tol).
COLOURS = ("#0072b2", "#e69f00", "#009e73", "#cc79a7", "#56b4e9", "#d55e00", "#f0e442",
           "#000000", "#882255", "#44aa99", "#999933", "#aa4499")

#: The site's stylesheet and its table-sorting script, package data beside this module.
ASSETS = importlib.resources.files("benchmark.tables") / "assets"
STYLE = (ASSETS / "style.css").read_text(encoding="utf-8")
SCRIPT = (ASSETS / "sort.js").read_text(encoding="utf-8")


def esc(value: object) -> str:
    """`value` as text safe inside HTML element content and quoted attributes."""
    return html.escape(str(value), quote=True)


def slug(name: str) -> str:
    """A string usable in an ``id`` and a file name: lower-case letters, digits, ``-``, ``_``."""
    return re.sub(r"[^a-z0-9_-]", "-", str(name).lower()) or "-"


def _http_url(value: str | None) -> str | None:
    """`value` if it is an http(s) URL (the only links the site makes from metadata), else None."""
    return value if value and re.match(r"^https?://[^\s<>\"']+$", value) else None


def kind_of(coll: Collection, suite: str, method: str) -> str:
    """`REFERENCE`, `SUBMISSION` or `OUTSIDE` for the results of (suite, method)."""
    from benchmark.agent import methods

    if coll.origins.get((suite, method)) == "submission":
        return SUBMISSION
    return REFERENCE if method in methods() else OUTSIDE


def badge(kind: str) -> str:
    """The label shown beside a method name."""
    return f'<span class="badge {esc(kind)}" title="{esc(KIND_TEXT[kind])}">{esc(kind)}</span>'


#: What a submission's verification word means (`benchmark.verify`), shown on hover.
VERIFICATION_TEXT = {
    "verified": "every result's final evaluation replayed, episode by episode, with the "
                     "submitted agent and code (rewardless submit verify)",
    "failed": "some result's final evaluation did not replay as recorded (see "
                   "verification.json in the submission)",
    "unverified": "no agents submitted, or not verified yet: the numbers are as submitted",
}


def verification_badge(meta: dict[str, dict[str, str | None]], method: str) -> str:
    """The verified / failed / unverified label of a submission ("" for other methods)."""
    state = (meta.get(method) or {}).get("verification")
    if state is None:
        return ""
    return (f'<span class="badge verification {esc(state)}" data-verification="{esc(state)}" '
            f'title="{esc(VERIFICATION_TEXT.get(state, ""))}">{esc(state)}</span>')


def _page(title: str, profile: str | None, body: str, depth: int) -> str:
    up = "../" * depth
    head = f' <span class="profile">profile {esc(profile)}</span>' if profile else ""
    warn = (f'<p class="warning">{esc(PROFILE_NOTES[profile])}</p>'
            if profile == "smoke" else "")
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        # No network at view time: nothing but this site's own files may load.
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'self'; "
        "img-src 'self' data:; style-src 'self'; script-src 'self'\">\n"
        f"<title>{esc(title)}{' (' + esc(profile) + ')' if profile else ''}</title>\n"
        "<link rel=\"icon\" href=\"data:,\">\n"  # else browsers ask the server for favicon.ico
        f"<link rel=\"stylesheet\" href=\"{up}style.css\">\n</head>\n<body>\n"
        f"<nav><a href=\"{up}index.html\">Rewardless leaderboard</a></nav>\n"
        f"<h1>{esc(title)}{head}</h1>\n{warn}\n{body}\n"
        f"<script src=\"{up}sort.js\"></script>\n</body>\n</html>\n"
    )


def _fraction(value: float) -> str:
    """A success rate in percent, as every table shows one."""
    return f"{100 * value:.1f}%"


#: The reasons a cell is empty, as a page shows them (the full text on hover), so that a table
#: of empty cells still fits a window.
SHORT_REASONS = {STALE: "stale: rerun", NOT_RUN: "not run"}


def _cell_td(c: Cell, profile: str, href: str | None, paper: bool) -> str:
    """A numeric ``<td>``: the interval (and the published value), linked to its provenance."""
    if c.ours is None:
        short = SHORT_REASONS.get(str(c.reason), str(c.reason))
        text = (f'<span title="{esc(c.reason)}">{esc(short)}</span>'
                + (f'<br><span class="paper">paper {esc(c.paper)}</span>' if paper else ""))
        return f'<td class="none" data-profile="{esc(profile)}">{text}</td>'
    seeds = ",".join(map(str, c.seeds))
    title = (f"profile {profile}; mean over seeds {seeds} of each seed's success rate over the "
             f"scored checkpoints; {stats.INTERVAL_METHOD}"
             + (f"; only {len(c.seeds)} of the protocol's {c.expected} seeds" if c.missing_seeds
                else "") + "; click for provenance")
    inner = f'<span class="ours">{esc(c.interval_text)}</span>{esc(c.missing_seeds)}'
    if href:
        inner = f'<a href="{esc(href)}">{inner}</a>'
    if paper:
        inner += f'<br><span class="paper">paper {esc(c.paper)}</span>'
    return (f'<td class="num" data-value="{c.ours.value!r}" data-profile="{esc(profile)}" '
            f'data-seeds="{esc(seeds)}" title="{esc(title)}">{inner}</td>')


def curve_svg(coll: Collection, suite: str, task: str, methods: list[str],
              colours: dict[str, str], kinds: dict[str, str]) -> str:
    """An inline SVG of `task`'s learning curves: mean success over seeds per checkpoint."""
    p = protocol_mod.get(suite, coll.profile)
    w, h, left, right, top, bottom = 300, 180, 34, 10, 22, 28
    x_max = max(p.train_steps, 1)

    def x(step: float) -> float:
        return left + (w - left - right) * step / x_max

    def y(rate: float) -> float:
        return top + (h - top - bottom) * (1 - rate)

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
        f'viewBox="0 0 {w} {h}" role="img" class="curve" data-task="{esc(task)}" '
        f'aria-label="{esc(f"learning curves of {task} on {suite}, profile {coll.profile}")}">',
        f"<title>{esc(f'{task}: success rate per checkpoint (profile {coll.profile})')}</title>",
        f'<rect x="{x(p.scored_steps[0] - p.checkpoint_every / 2):.1f}" y="{top}" '
        f'width="{x(p.train_steps) - x(p.scored_steps[0] - p.checkpoint_every / 2):.1f}" '
        f'height="{h - top - bottom}" fill="#eeeeee"><title>scored checkpoints</title></rect>',
        f'<text x="{w / 2}" y="14" text-anchor="middle" font-size="12">{esc(task)} '
        f'({esc(coll.profile)})</text>',
    ]
    for rate in (0.0, 0.5, 1.0):
        parts.append(f'<line x1="{left}" x2="{w - right}" y1="{y(rate):.1f}" y2="{y(rate):.1f}" '
                     'stroke="#cccccc" stroke-width="0.5"/>')
        parts.append(f'<text x="{left - 4}" y="{y(rate) + 4:.1f}" text-anchor="end" '
                     f'font-size="10">{rate:.1f}</text>')
    parts.append(f'<text x="{x(0)}" y="{h - 14}" font-size="10">0</text>')
    parts.append(f'<text x="{x(x_max)}" y="{h - 14}" text-anchor="end" font-size="10">'
                 f'{x_max} steps</text>')
    for method in methods:
        by_step: dict[int, list[float]] = defaultdict(list)
        for points in coll.curves(suite, method, task).values():
            for step, rate in points:
                by_step[step].append(rate)
        if not by_step:
            continue
        pts = [(s, sum(v) / len(v), len(v)) for s, v in sorted(by_step.items())]
        dash = ' stroke-dasharray="5 3"' if kinds[method] != REFERENCE else ""
        line = " ".join(f"{x(s):.1f},{y(r):.1f}" for s, r, _ in pts)
        parts.append(f'<polyline points="{line}" fill="none" stroke="{colours[method]}" '
                     f'stroke-width="1.6"{dash}><title>{esc(method)}</title></polyline>')
        for s, r, n in pts:
            tip = f"{method}, step {s}: {r:.2f} (mean of {n} seeds, profile {coll.profile})"
            parts.append(f'<circle cx="{x(s):.1f}" cy="{y(r):.1f}" r="2.2" '
                         f'fill="{colours[method]}"><title>{esc(tip)}</title></circle>')
    parts.append("</svg>")
    return "\n".join(parts)


def _hardware(result: RunResult) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(result.hardware.items()))


def _provenance(coll: Collection, suite: str, method: str, kind: str,
                meta: dict[str, dict[str, str | None]]) -> str:
    """The runs behind every cell of (suite, method): seeds, code, data, hardware, profile."""
    runs = sorted(coll.runs[(suite, method)], key=lambda r: (r.task or "", r.seed))
    origin = "submissions/" + method if kind == SUBMISSION else "results"
    checked = verification_badge(meta, method) if kind == SUBMISSION else ""
    out = [f'<section class="prov" id="prov-{slug(method)}">',
           f"<h3>{esc(method)} {badge(kind)}{checked} <small>provenance, profile "
           f"{esc(coll.profile)}</small></h3>"]
    if kind == SUBMISSION and method in meta:
        m = meta[method]
        url = _http_url(m.get("url"))
        contact = m.get("contact") or ""
        contact_html = (f'<a href="{esc(contact)}">{esc(contact)}</a>' if _http_url(contact)
                        else esc(contact))
        out.append(f"<p>{esc(m.get('description') or '')}<br>contact: {contact_html}"
                   + (f'; code: <a href="{esc(url)}">{esc(url)}</a>' if url else "") + "</p>")
    out.append("<table><thead><tr><th>task</th><th>seed</th><th>profile</th>"
               "<th>score (scored checkpoints)</th><th>code version</th><th>method source</th>"
               "<th>datasets (content id)</th><th>hardware</th><th>diverged</th>"
               "<th>file</th></tr></thead><tbody>")
    seed_scores = coll.seed_scores(suite, method)
    for r in runs:
        tasks = [r.task] if r.task else list(r.protocol["tasks"])
        score = "; ".join(f"{t} {_fraction(seed_scores[r.seed][t])}" for t in tasks
                          if t in seed_scores.get(r.seed, {}))
        data = "<br>".join(f'{esc(d.id)} <span class="mono" title="sha256 {esc(d.sha256)}">'
                           f"{esc(d.sha256[:16])}</span> ({esc(d.view)})" for d in r.datasets)
        source = (f'<span class="mono" title="sha256 {esc(r.method_source)}">'
                  f"{esc(r.method_source[:16])}</span>" if r.method_source else "-")
        path = f"{origin}/{result_path(Path(), r.profile, r.suite, r.method, r.task, r.seed)}"
        out.append(
            f'<tr id="run-{slug(method)}-{slug(r.task or "all")}-seed{r.seed}">'
            f"<td>{esc(r.task or 'all tasks')}</td><td>{r.seed}</td><td>{esc(r.profile)}</td>"
            f"<td>{esc(score)}</td><td class=\"mono\">{esc(r.code_version)}</td>"
            f"<td>{source}</td><td>{data}</td><td>{esc(_hardware(r))}; torch threads "
            f"{r.torch_threads}</td><td>{esc(r.diverged_at if r.diverged_at else '-')}</td>"
            f'<td class="mono">{esc(path)}</td></tr>')
    out.append("</tbody></table></section>")
    return "\n".join(out)


def suite_page(coll: Collection, suite: str, meta: dict[str, dict[str, str | None]]) -> str:
    """The page of one suite at one profile: leaderboard, curves, provenance."""
    profile = coll.profile
    p = protocol_mod.get(suite, profile)
    header, rows = leaderboard_cells(coll, suite)
    kinds = {m: kind_of(coll, suite, m) for m, _ in rows}
    body = [f"<p>{esc(p.domain)} domain; {len(p.tasks)} tasks; protocol {esc(p.hash)}: "
            f"{p.train_steps} training steps, the final {p.scored_checkpoints} checkpoints "
            f"scored, {p.eval_episodes} evaluation episodes per task and checkpoint, seeds "
            f"{esc(','.join(map(str, p.seeds)))}. Success rate in %, mean over seeds "
            f"[{esc(stats.INTERVAL_METHOD)}]. Click a column header to sort, a "
            "number for the runs behind it.</p>",
            "<h2>Leaderboard</h2>",
            f'<table class="sortable board" id="board" data-profile="{esc(profile)}" '
            f'data-suite="{esc(suite)}"><caption>{esc(suite)}, profile {esc(profile)}'
            "</caption><thead><tr>"
            f'<th data-sort="text">{esc(header[0])}</th><th data-sort="text">kind</th>'
            + "".join(f'<th data-sort="number" data-column="{esc(h)}">{esc(h)}</th>'
                      for h in header[1:])
            + "</tr></thead><tbody>"]
    for method, cells in rows:
        kind = kinds[method]
        body.append(f'<tr class="{esc(kind)}" data-method="{esc(method)}">'
                    f"<td>{esc(method)}</td><td>{badge(kind)}"
                    f"{verification_badge(meta, method) if kind == SUBMISSION else ''}</td>"
                    + "".join(_cell_td(c, profile, f"#prov-{slug(method)}", paper=False)
                              for c in cells) + "</tr>")
    body.append("</tbody></table>")
    stale = sorted(m for s, m in coll.stale if s == suite and (s, m) not in coll.runs)
    if stale:
        body.append(f"<p class=\"muted\">Stale results, not scored (rerun them): "
                    f"{esc(', '.join(stale))}.</p>")
    methods = [m for m, _ in rows]
    colours = {m: COLOURS[i % len(COLOURS)] for i, m in enumerate(methods)}
    body.append("<h2>Learning curves</h2><p>Mean success rate over seeds at each checkpoint; "
                "grey: the scored checkpoints; dashed: not a reference baseline.</p>")
    body.append('<ul class="legend">' + "".join(
        f'<li><svg class="swatch" width="18" height="6" aria-hidden="true"><rect width="18" '
        f'height="6" fill="{colours[m]}"/></svg>{esc(m)}'
        f"{badge(kinds[m])}</li>" for m in methods) + "</ul>")
    body.append('<div class="curves">' + "".join(
        curve_svg(coll, suite, t, methods, colours, kinds) for t in p.tasks) + "</div>")
    body.append("<h2>Provenance</h2>")
    body += [_provenance(coll, suite, m, kinds[m], meta) for m in methods]
    return _page(f"{suite}", profile, "\n".join(body), depth=1)


def tables_page(coll: Collection, paper: dict) -> str:
    """The paper tables at one profile: ours beside the published values."""
    profile = coll.profile
    body = [f"<p>Cells: ours, mean over seeds [{esc(stats.INTERVAL_METHOD)}] at "
            f"profile {esc(profile)}, then the paper's published value (mean ± its 95% CI). "
            "Scores use the final checkpoints fixed by the protocol, never the best one.</p>"]
    for spec in TABLES:
        header, rows = table_cells(coll, spec, paper)
        unit = "success rate in %" + (" (the paper prints fractions; its values here x100)"
                                      if spec.unit == "fraction" else "")
        body.append(f'<h2 id="{slug(spec.id)}">{esc(spec.paper)}: {esc(spec.title)}</h2>')
        body.append(f'<table class="paper-table" data-table="{esc(spec.id)}"><caption>'
                    f"{esc(unit)}; profile {esc(profile)}</caption><thead><tr>"
                    + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr></thead><tbody>")
        for label, cells in rows:
            tds = []
            for c in cells:
                href = (f"{slug(c.suite)}.html#prov-{slug(c.method)}"
                        if (c.suite, c.method) in coll.runs else None)
                tds.append(_cell_td(c, profile, href, paper=True))
            body.append(f"<tr><th>{esc(label)}</th>{''.join(tds)}</tr>")
        body.append("</tbody></table>")
    return _page("Paper tables", profile, "\n".join(body), depth=1)


def _finite(x: float) -> float | None:
    """``x``, or None (JSON null) where it is no number: JSON has no NaN."""
    return x if math.isfinite(x) else None


def _interval_td(i: stats.Interval, profile: str, points: bool = False) -> str:
    """A numeric ``<td>`` of an estimate with its interval (`points`: percentage points)."""
    text = i.text(signed=True, digits=1) if points else i.text()
    return (f'<td class="num" data-value="{i.value!r}" data-low="{i.low!r}" '
            f'data-high="{i.high!r}" data-profile="{esc(profile)}">{esc(text)}</td>')


def findings_page(coll: Collection, paper: dict,
                  findings: tuple[Finding, ...] = FINDINGS) -> str:
    """The papers' findings checked on one profile, and each suite's aggregate statistics."""
    profile = coll.profile
    body = [f"<p>{esc(findings_note(profile))}</p>",
            "<h2>The papers' findings</h2>",
            f'<table class="sortable findings" id="findings" data-profile="{esc(profile)}">'
            f"<caption>profile {esc(profile)}</caption><thead><tr>"
            '<th data-sort="text">finding</th><th data-sort="text">suite</th>'
            '<th data-sort="text">a vs b (ours, %)</th>'
            '<th data-sort="number">a - b [95% CI]</th><th data-sort="number">P(a &gt; b)</th>'
            '<th data-sort="text">seeds</th><th data-sort="text">verdict</th>'
            '<th data-sort="text">paper</th></tr></thead><tbody>']
    for r in finding_rows(coll, paper, findings):
        f, c = r.finding, r.comparison
        head = (f'<tr data-claim="{esc(f.claim)}" data-a="{esc(f.a)}" data-b="{esc(f.right)}" '
                f'data-verdict="{esc(c.verdict if c else "no results")}">'
                f'<td>{esc(f.claim)} <small>({esc(f.source)})</small>'
                + (f'<br><small class="note">At this profile: {esc(r.note)}</small>' if r.note
                   else "") + f'</td><td>{esc(f.suite)}</td>')
        if c is None:
            # One cell per column (no colspan), so that sorting any column finds its cell.
            body.append(head + f'<td class="none">{esc(r.missing_text)}'
                        '</td><td class="none"></td><td class="none"></td><td class="none"></td>'
                        f'<td class="verdict">no results</td><td>{esc(r.published)}</td></tr>')
            continue
        diff = stats.Interval(c.diff, c.low, c.high)
        body.append(head + f"<td>{c.mean_a:.1f} vs {c.mean_b:.1f}</td>"
                    + _interval_td(diff, profile, points=True)
                    + _interval_td(c.p_improvement, profile)
                    + f"<td>{c.seeds_text}</td>"
                    f'<td class="verdict">{esc(c.verdict)}</td><td>{esc(r.published)}</td></tr>')
    body.append("</tbody></table>")
    body.append(f"<h2>Aggregate statistics</h2><p>{esc(AGGREGATES_NOTE)}</p>")
    rows = aggregate_rows(coll)
    for suite in dict.fromkeys(r.suite for r in rows):
        mine = [r for r in rows if r.suite == suite]
        body.append(f'<h3 id="aggregates-{slug(suite)}">{esc(suite)}</h3>'
                    f'<table class="sortable aggregates" data-suite="{esc(suite)}" '
                    f'data-profile="{esc(profile)}"><thead><tr>'
                    '<th data-sort="text">method</th><th data-sort="number">seeds</th>'
                    '<th data-sort="number">IQM [95% CI]</th>'
                    f'<th data-sort="number">P(method &gt; {esc(mine[0].reference)})</th>'
                    "</tr></thead><tbody>")
        for r in mine:
            poi = ('<td class="none">reference</td>' if r.p_improvement is None
                   else _interval_td(r.p_improvement, profile))
            body.append(f'<tr data-method="{esc(r.method)}"><td><a href="{esc(slug(suite))}.html'
                        f'#prov-{slug(r.method)}">{esc(r.method)}</a></td><td>{r.seeds}</td>'
                        + _interval_td(r.iqm, profile) + poi + "</tr>")
        body.append("</tbody></table>")
    return _page("Findings and aggregates", profile, "\n".join(body), depth=1)


def scores_json(coll: Collection) -> str:
    """The site's numbers as JSON: per suite and method, its kind, per-seed scores and cells."""
    out: dict = {"profile": coll.profile, "suites": {}}
    for suite in sorted({s for s, _ in coll.runs}):
        header, rows = leaderboard_cells(coll, suite)
        entry: dict = {"tasks": list(protocol_mod.get(suite, coll.profile).tasks), "methods": {}}
        for method, cells in rows:
            entry["methods"][method] = {
                "kind": kind_of(coll, suite, method),
                "seed_scores": {str(k): v for k, v in coll.seed_scores(suite, method).items()},
                "cells": {h: None if c.ours is None else {
                    "mean": c.ours.value, "low": _finite(c.ours.low), "high": _finite(c.ours.high),
                    "seeds": list(c.seeds)} for h, c in zip(header[1:], cells, strict=True)},
            }
        out["suites"][suite] = entry
    return json.dumps(out, indent=1, sort_keys=True) + "\n"


def standings(coll: Collection, suite: str, paper: dict) -> list[tuple[str, Cell, float | None]]:
    """Every method of `suite` by its mean over the suite's tasks, best first, with the paper's.

    (method, its average `Cell`, the published average as a fraction where a paper table
    prints one for that method and suite, else None). Methods without a score come last.
    """
    _, rows = leaderboard_cells(coll, suite)
    published: dict[str, float] = {}
    for spec in TABLES:
        for col in spec.columns:
            if col.suite != suite or col.task is not None:
                continue
            for method, _ in spec.methods:
                raw = paper.get(spec.id, {}).get(method, {}).get(col.key)
                value = raw[0] if isinstance(raw, list) and raw else raw
                if isinstance(value, (int, float)) and method not in published:
                    published[method] = value / 100 if spec.unit == "percent" else value
    out = [(method, cells[-1], published.get(method)) for method, cells in rows]
    return sorted(out, key=lambda r: (r[1].ours is None, -(r[1].ours.value if r[1].ours
                                                           else 0.0), r[0]))


def standings_svg(coll: Collection, suite: str, rows: list[tuple[str, Cell, float | None]],
                  kinds: dict[str, str]) -> str:
    """Methods ranked by mean success over the suite's tasks: a dot, its interval, the paper's.

    Percent everywhere; a hollow diamond marks the published value where there is one.
    """
    scored = [r for r in rows if r[1].ours is not None]
    label_w, plot_w, row_h, top = 190, 420, 20, 30
    w, h = label_w + plot_w + 170, top + row_h * max(1, len(scored)) + 26

    def x(rate: float) -> float:
        return label_w + plot_w * min(max(rate, 0.0), 1.0)

    title = (f"{suite} at profile {coll.profile}: success rate (%) over the suite's tasks, mean "
             f"over seeds, {stats.INTERVAL_METHOD}")
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
             f'viewBox="0 0 {w} {h}" role="img" class="standings" data-suite="{esc(suite)}" '
             f'aria-label="{esc(title)}"><title>{esc(title)}</title>']
    for tick in (0, 25, 50, 75, 100):
        parts.append(f'<line x1="{x(tick / 100):.1f}" x2="{x(tick / 100):.1f}" y1="{top - 6}" '
                     f'y2="{h - 22}" stroke="#dddddd" stroke-width="1"/>'
                     f'<text x="{x(tick / 100):.1f}" y="{top - 10}" text-anchor="middle" '
                     f'font-size="10">{tick}%</text>')
    for i, (method, c, pub) in enumerate(scored):
        y = top + row_h * i + row_h / 2
        ci = c.ours
        colour = "#0072b2" if kinds.get(method) == REFERENCE else "#d55e00"
        text = c.interval_text.replace("(no interval)", "(1 seed)")
        parts.append(f'<g class="standing" data-method="{esc(method)}" '
                     f'data-value="{ci.value!r}">'
                     f'<text x="{label_w - 8}" y="{y + 4:.1f}" text-anchor="end" '
                     f'font-size="12">{esc(method)}</text>')
        if ci.bounded:
            parts.append(f'<line x1="{x(ci.low):.1f}" x2="{x(ci.high):.1f}" y1="{y:.1f}" '
                         f'y2="{y:.1f}" stroke="{colour}" stroke-width="2"/>')
        seeds = ",".join(map(str, c.seeds))
        tip = f"{method}: {100 * ci.value:.1f}% ({text}; seeds {seeds})"
        parts.append(f'<circle cx="{x(ci.value):.1f}" cy="{y:.1f}" r="4" fill="{colour}">'
                     f"<title>{esc(tip)}</title></circle>")
        if pub is not None:
            d, px = 5, x(pub)
            parts.append(f'<path d="M{px:.1f},{y - d:.1f} L{px + d:.1f},{y:.1f} '
                         f'L{px:.1f},{y + d:.1f} L{px - d:.1f},{y:.1f} Z" fill="none" '
                         f'stroke="#333333" stroke-width="1.2" class="published">'
                         f'<title>{esc(f"{method}, the paper: {100 * pub:.1f}%")}</title></path>')
        few = f" ({len(c.seeds)} of {c.expected} seeds)" if c.missing_seeds else ""
        parts.append(f'<text x="{label_w + plot_w + 8}" y="{y + 4:.1f}" font-size="11">'
                     f"{100 * ci.value:.1f}%{esc(few)}</text></g>")
    parts.append(f'<text x="{label_w}" y="{h - 6}" font-size="10" fill="#555555">dot: ours '
                 "(line: its interval; none from one seed); diamond: the paper's, at its own "
                 "setting</text></svg>")
    return "".join(parts)


def _index(colls: list[Collection], meta: dict[str, dict[str, str | None]]) -> str:
    body = ["<p>Offline RL without rewards: every number below is recomputed from validated "
            "result files (<code>benchmark.results.check</code>) through the score layer. "
            "Profiles are never mixed on a page. "
            + "".join(f"{badge(k)} {esc(KIND_TEXT[k])}. " for k in KIND_TEXT) + "</p>"]
    if not colls:
        body.append("<p>No results yet.</p>")
    paper = paper_values()
    order = {p: i for i, p in enumerate(("cpu", "paper", "smoke", "ci"))}
    for coll in sorted(colls, key=lambda c: order.get(c.profile, len(order))):
        profile = coll.profile
        body.append(f'<h2 id="profile-{slug(profile)}">Profile '
                    f'<span class="profile">{esc(profile)}</span></h2>')
        body.append(f"<p>{esc(PROFILE_NOTES.get(profile, ''))}</p>")
        suites = sorted({s for s, _ in coll.runs})
        if profile != "smoke":  # who leads, by how much, how sure: before any table
            for suite in suites:
                kinds = {m: kind_of(coll, suite, m) for s, m in coll.runs if s == suite}
                body.append(f'<h3><a href="{esc(slug(profile))}/{esc(slug(suite))}.html">'
                            f"{esc(suite)}</a></h3>"
                            f'<div class="standings-wrap">'
                            f"{standings_svg(coll, suite, standings(coll, suite, paper), kinds)}"
                            "</div>")
        items = []
        for suite in suites:
            kinds = [kind_of(coll, suite, m) for s, m in coll.runs if s == suite]
            counts = ", ".join(f"{kinds.count(k)} {k}" for k in KIND_TEXT if kinds.count(k))
            items.append(f'<li><a href="{esc(slug(profile))}/{esc(slug(suite))}.html">'
                         f"{esc(suite)}</a> ({esc(counts)})</li>")
        items.append(f'<li><a href="{esc(slug(profile))}/tables.html">paper tables</a>, ours '
                     "beside the published values</li>")
        items.append(f'<li><a href="{esc(slug(profile))}/findings.html">the papers\' '
                     "findings</a>, checked with their intervals, and aggregate statistics</li>")
        items.append(f'<li><a href="{esc(slug(profile))}/scores.json">scores.json</a> (the '
                     "numbers of these pages)</li>")
        body.append("<ul>" + "".join(items) + "</ul>")
        if coll.rejected:
            body.append("<h3>Rejected result files (not scored)</h3><ul>" + "".join(
                f"<li><code>{esc(path)}</code>: {esc('; '.join(map(str, problems)))}</li>"
                for path, problems in sorted(coll.rejected.items())) + "</ul>")
    if meta:
        body.append("<h2>Submissions</h2><ul>")
        for method, m in sorted(meta.items()):
            body.append(f"<li>{esc(method)} {badge(SUBMISSION)}"
                        f"{verification_badge(meta, method)}: {esc(m.get('description'))} "
                        f"<small>contact {esc(m.get('contact'))}</small></li>")
        body.append("</ul>")
    return _page("Rewardless leaderboard", None, "\n".join(body), depth=0)


def sources(results_root: Path, submissions_root: Path | None) -> list[Source]:
    """The results root and every submission folder under `submissions_root`, as `Source`s."""
    out = [Source(Path(results_root), "results")]
    if submissions_root is not None and Path(submissions_root).is_dir():
        out += [Source(d, "submission") for d in sorted(Path(submissions_root).iterdir())
                if d.is_dir() and not d.name.startswith(".")]
    return out


def submission_meta(submissions_root: Path | None) -> dict[str, dict[str, str | None]]:
    """Method -> the shown fields of each accepted submission's metadata (unreadable: skipped)."""
    from benchmark.submission import SubmissionError, load_meta, verification_status

    out: dict[str, dict[str, str | None]] = {}
    if submissions_root is None or not Path(submissions_root).is_dir():
        return out
    for d in sorted(Path(submissions_root).iterdir()):
        if d.is_dir() and not d.name.startswith("."):
            try:
                m = load_meta(d)
            except SubmissionError:
                continue  # its results still show, as an outside method without metadata
            out[m.method] = {"description": m.description, "contact": m.contact, "url": m.url,
                             "verification": verification_status(d)}
    return out


def render_site(colls: list[Collection], meta: dict[str, dict[str, str | None]]) -> dict[str, str]:
    """Relative path -> content of every file of the site for these collections."""
    files = {"index.html": _index(colls, meta), "style.css": STYLE, "sort.js": SCRIPT,
             MARKER: "Built by `rewardless leaderboard build`; rebuilt from results, not edited.\n"}
    paper = paper_values()
    for coll in colls:
        base = slug(coll.profile)
        for suite in sorted({s for s, _ in coll.runs}):
            files[f"{base}/{slug(suite)}.html"] = suite_page(coll, suite, meta)
        files[f"{base}/tables.html"] = tables_page(coll, paper)
        files[f"{base}/findings.html"] = findings_page(coll, paper)
        files[f"{base}/scores.json"] = scores_json(coll)
    return files


class SiteError(RewardlessError):
    """The site cannot be written where it was asked to go."""


@dataclass(frozen=True)
class SiteBuild:
    """What `build` wrote and which result files it left out.

    Attributes:
        files: Every file of the site, under its folder.
        rejected: Result files `benchmark.results.check` rejected (any profile), with problems.
    """

    files: list[Path]
    rejected: dict[Path, list[Problem]]


def build(results_root: Path, out: Path, submissions_root: Path | None = None) -> SiteBuild:
    """Render the site of every profile's results (and submissions) into `out`, atomically.

    Args:
        results_root: Root of ``<profile>/<suite>/<method>/...`` result files.
        out: The site folder; replaced as a whole (it must be a previous site or absent).
        submissions_root: Folder of accepted submissions (``<method>/<profile>/...``), or None.

    Returns:
        The files written and the result files left out (they are listed on the index too).

    Raises:
        SiteError: `out` exists, is not empty and is not a site this function built.
    """
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not (out / MARKER).is_file():
        raise SiteError(f"{out}: not a site built by rewardless (no {MARKER}); refusing "
                              "to replace it: choose an empty or new folder")
    roots = sources(results_root, submissions_root)
    colls = []
    for profile in protocol_mod.PROFILES:
        coll = collect(roots, profile, strict=False)
        if coll.runs or coll.rejected:
            colls.append(coll)
    files = render_site(colls, submission_meta(submissions_root))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".partial"))
    try:
        for rel, text in files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        os.chmod(tmp, 0o755)  # mkdtemp's 0700 would hide the site from a web server's user
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".old"))
            out.replace(old / "site")
        tmp.replace(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    rejected = {path: problems for coll in colls for path, problems in coll.rejected.items()}
    return SiteBuild([out / rel for rel in files], rejected)
