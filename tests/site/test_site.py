"""The static site: built from the score layer only, and working in a real headless Chromium."""

import contextlib
import functools
import json
import os
import re
import shutil
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest
from cdp import Browser, chromium_binary
from site_runs import OUTSIDE

from benchmark import stats
from benchmark.cli import main
from benchmark.submission import add
from benchmark.tables.findings import FINDINGS, Finding, compare
from benchmark.tables.scores import collect
from benchmark.tables.site import MARKER, SiteError, build, findings_page, sources

#: Where a screenshot for the docs is also written when set (``docs/site-screenshot.png``).
SCREENSHOT_VAR = "REWARDLESS_SITE_SCREENSHOT"


@pytest.fixture
def site(results, bundle, tmp_path):
    subs = tmp_path / "submissions"
    add(bundle, subs, results)
    out = tmp_path / "site"
    built = build(results, out, subs)
    assert built.rejected == {}
    coll = collect(sources(results, subs), "smoke")
    return out, coll


def test_numbers_are_the_score_layers(site):
    out, coll = site
    data = json.loads((out / "smoke" / "scores.json").read_text())
    methods = data["suites"]["toy"]["methods"]
    assert {m: v["kind"] for m, v in methods.items()} == {
        "bc": "reference", "random": "reference", OUTSIDE: "submission"}
    for method, entry in methods.items():
        seeds = coll.seed_scores("toy", method)
        assert entry["seed_scores"] == {str(k): v for k, v in seeds.items()}
        for task in data["suites"]["toy"]["tasks"]:
            assert entry["cells"][task]["mean"] == float(np.mean([s[task] for s in
                                                                  seeds.values()]))
    page = (out / "smoke" / "toy.html").read_text()
    assert 'class="submission" data-method="success-filtered-bc"' in page
    assert "&lt;b&gt;only&lt;/b&gt;" in page and "<b>only</b>" not in page  # escaped
    numbers = re.findall(r'<td class="num"[^>]*>', page)
    assert numbers and all('data-profile="smoke"' in td for td in numbers)
    assert not (out / "cpu").exists()  # no cpu results: no cpu pages, never a mix


def _rows(page: str, table_id: str) -> list[str]:
    body = page.split(f'id="{table_id}"', 1)[1].split("</table>", 1)[0]
    return re.findall(r"<tr data-[^>]*>.*?</tr>", body, flags=re.S)


def test_findings_page_numbers_are_the_score_layers(site):
    out, coll = site
    page = (out / "smoke" / "findings.html").read_text()
    assert 'href="smoke/findings.html"' in (out / "index.html").read_text()
    assert "Smoke results check the plumbing only" in page
    # The papers' findings concern suites without results here: each row says so, none scores.
    rows = _rows(page, "findings")
    assert [re.search(r'data-claim="([^"]*)"', r).group(1) for r in rows] == [
        f.claim for f in FINDINGS]
    assert all('data-verdict="no results"' in r for r in rows)
    # Aggregates: rliable's IQM of each method's (seeds x tasks) matrix, as the score layer has it.
    agg = page.split('data-suite="toy"', 1)[1].split("</table>", 1)[0]
    for method in ("bc", "random", OUTSIDE):
        row = re.search(rf'<tr data-method="{method}">.*?</tr>', agg, flags=re.S).group(0)
        iqm = stats.iqm(coll.suite_scores("toy", method), reps=1000)
        values = [float(v) for v in re.findall(r'data-value="([^"]+)"', row)]
        assert values[0] == iqm.value
        assert (len(values) == 1) == (method == "bc")  # bc is the reference: no P(improvement)

    # A finding on the toy suite is checked like the papers' ones: verdict and interval.
    toy = Finding("BC beats random", "a test", "toy", "bc", "random", "greater", "-")
    page = findings_page(coll, {}, (toy,))
    (row,) = _rows(page, "findings")
    c = compare(coll.counts("toy", "bc")[0], coll.counts("toy", "random")[0], "greater")
    assert f'data-verdict="{c.verdict}"' in row
    diff, low, high = (float(v) for v in re.search(
        r'data-value="([^"]+)" data-low="([^"]+)" data-high="([^"]+)"', row).groups())
    assert (diff, low, high) == (c.diff, c.low, c.high)


def test_the_site_is_self_contained_reproducible_and_replaced_whole(site, results, tmp_path):
    out, _ = site
    texts = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    for rel, raw in texts.items():
        text = raw.decode()
        assert not re.search(r'(src|href)="(https?:)?//', text.replace(
            'href="https://example.org/', "")), rel  # only the submitter's own links
        assert "@import" not in text and "url(" not in text, rel
    again = build(results, tmp_path / "again", tmp_path / "submissions")
    assert {p.relative_to(tmp_path / "again"): p.read_bytes() for p in again.files} == texts
    build(results, out, None)  # replaced as a whole: the submission's rows are gone
    assert OUTSIDE not in (out / "smoke" / "toy.html").read_text()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".site")] == []
    other = tmp_path / "documents"
    other.mkdir()
    (other / "thesis.tex").write_text("keep me")
    with pytest.raises(SiteError, match=MARKER):
        build(results, other, None)
    assert main(["leaderboard", "build", "--results", str(results), "--out", str(other)]) == 2
    assert (other / "thesis.tex").read_text() == "keep me"


@contextlib.contextmanager
def _serving(folder):
    """A static server of `folder` on 127.0.0.1 for the block (its URL), stopped after it."""
    handler = functools.partial(_QuietHandler, directory=str(folder))
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    httpd.timeout = 5
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.1},
                              daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=10)


@pytest.fixture
def server(site):
    with _serving(site[0]) as url:
        yield url


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


BOARD_ROWS = """Array.from(document.querySelectorAll("#board tbody tr")).map(r => ({
  method: r.dataset.method, kind: r.className,
  cells: Array.from(r.querySelectorAll("td.num")).map(td => ({
    value: parseFloat(td.dataset.value), text: td.querySelector(".ours").textContent,
    profile: td.dataset.profile}))}))"""


@pytest.mark.timeout(120)
@pytest.mark.skipif(chromium_binary() is None,
                    reason="chromium is not installed (Debian: apt-get install chromium)")
def test_in_headless_chromium(site, server, tmp_path):
    _, coll = site
    with Browser(chromium_binary()) as browser:
        for page in ("index.html", "smoke/tables.html", "smoke/findings.html", "smoke/toy.html"):
            browser.goto(f"{server}/{page}")
            assert browser.errors() == [], page
        assert all(url.startswith(server) for url in browser.requests()), browser.requests()

        browser.goto(f"{server}/smoke/findings.html")  # its tables sort too
        agg = '#findings ~ table.aggregates[data-suite="toy"]'
        iqm = (f'Array.from(document.querySelectorAll(\'{agg} tbody tr\')).map(r => '
               'parseFloat(r.cells[2].dataset.value))')
        browser.click(f'{agg} th:nth-child(3)')
        assert browser.eval(iqm) == sorted(browser.eval(iqm), reverse=True)
        browser.click('#findings th:nth-child(7)')  # the verdict column of every finding
        assert browser.errors() == []
        browser.goto(f"{server}/smoke/toy.html")

        rows = browser.eval(BOARD_ROWS)
        assert [r["method"] for r in rows] == ["bc", "random", OUTSIDE]
        assert [r["kind"] for r in rows] == ["reference", "reference", "submission"]
        tasks = browser.eval('Array.from(document.querySelectorAll("#board th[data-column]"))'
                             ".map(th => th.dataset.column)")
        for row in rows:
            seeds = coll.seed_scores("toy", row["method"])
            for task, c in zip(tasks, row["cells"], strict=True):
                per_seed = [s[task] for s in seeds.values()] if task != "average" else [
                    np.mean(list(s.values())) for s in seeds.values()]
                assert c["value"] == pytest.approx(float(np.mean(per_seed)), abs=1e-12)
                assert c["text"].startswith(f"{100 * np.mean(per_seed):.1f} [")
                assert c["profile"] == "smoke"

        average = rows[0]["cells"].index(rows[0]["cells"][-1])
        by_average = [r["method"] for r in sorted(rows, key=lambda r: -r["cells"][average]
                                                  ["value"])]
        browser.click('#board th[data-column="average"]')
        assert [r["method"] for r in browser.eval(BOARD_ROWS)] == by_average
        assert browser.eval('document.querySelector(\'#board th[data-column="average"]\')'
                            ".getAttribute('aria-sort')") == "descending"
        browser.click('#board th[data-column="average"]')
        assert [r["method"] for r in browser.eval(BOARD_ROWS)] == by_average[::-1] or \
            len({r["cells"][average]["value"] for r in rows}) < len(rows)
        browser.click("#board thead th:first-child")  # by name
        assert [r["method"] for r in browser.eval(BOARD_ROWS)] == sorted(r["method"]
                                                                         for r in rows)

        browser.click(f'#board tr[data-method="{OUTSIDE}"] td.num a')
        assert browser.eval("location.hash") == f"#prov-{OUTSIDE}"
        prov = browser.eval("document.querySelector(':target').textContent")
        assert "smoke" in prov and "sha256" not in prov  # ids shown, full hashes on hover
        for run in coll.runs[("toy", OUTSIDE)]:
            assert run.code_version in prov and run.method_source[:16] in prov
        assert browser.errors() == []
        browser.goto(f"{server}/smoke/toy.html")
        shot = browser.screenshot(tmp_path / "toy.png")
    assert shot.read_bytes().startswith(b"\x89PNG")
    if os.environ.get(SCREENSHOT_VAR):
        shutil.copyfile(shot, os.environ[SCREENSHOT_VAR])


def test_the_front_page_ranks_each_suites_methods_with_their_intervals(site):
    import dataclasses

    from benchmark.tables import site as site_mod

    _, coll = site
    rows = site_mod.standings(coll, "toy", {})
    values = [c.ours.value for _, c, _ in rows]
    assert values == sorted(values, reverse=True) and {m for m, _, _ in rows} == {
        "bc", "random", OUTSIDE}
    kinds = {m: site_mod.kind_of(coll, "toy", m) for _, m in coll.runs}
    svg = site_mod.standings_svg(coll, "toy", rows, kinds)
    drawn = re.findall(r'<g class="standing" data-method="([^"]+)" data-value="([^"]+)"', svg)
    assert [m for m, _ in drawn] == [m for m, _, _ in rows]
    assert [float(v) for _, v in drawn] == values
    assert svg.count("<line") >= 5 + sum(c.ours.bounded for _, c, _ in rows)  # ticks + intervals
    # On the front page of a profile that means something (not smoke), before the links.
    page = site_mod._index([dataclasses.replace(coll, profile="ci")], {})
    assert 'class="standings" data-suite="toy"' in page
    assert page.index('class="standings"') < page.index("paper tables</a>")
    assert 'class="standings"' not in site_mod._index([coll], {})  # smoke: numbers mean nothing


def test_the_published_value_is_drawn_beside_ours(site, monkeypatch):
    from benchmark.tables import site as site_mod
    from benchmark.tables.specs import Column, TableSpec

    _, coll = site
    spec = TableSpec(id="t", title="", paper="-", unit="percent", methods=(("bc", "BC"),),
                     columns=(Column("avg", "avg", "toy", None),), methods_as_rows=True)
    monkeypatch.setattr(site_mod, "TABLES", (spec,))
    rows = site_mod.standings(coll, "toy", {"t": {"bc": {"avg": [40.0, 5.0]}}})
    assert dict((m, p) for m, _, p in rows) == {"bc": 0.4, "random": None, OUTSIDE: None}
    svg = site_mod.standings_svg(coll, "toy", rows, {})
    assert svg.count('class="published"') == 1 and "the paper: 40.0%" in svg


#: Every table of the page whose content is wider than the table's box (it scrolls sideways).
OVERFLOWING = ("Array.from(document.querySelectorAll('table')).filter(t => t.scrollWidth > "
               "t.clientWidth + 1).map(t => t.id || t.className || t.caption?.textContent)")


@pytest.fixture(scope="module")
def committed_site(tmp_path_factory):
    """The site of the committed results (the widest real tables), served on 127.0.0.1."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out = tmp_path_factory.mktemp("committed") / "site"
    build(root / "leaderboard" / "results", out, None)
    with _serving(out) as url:
        yield url


@pytest.mark.parametrize("width", [1400, 900])
def test_pages_fit_the_window_in_headless_chromium(committed_site, tmp_path, width):
    """Tables fit a 1400 px window; at 900 px only tables scroll, never the page (issue 48)."""
    pages = ["index.html", "cpu/tables.html", "cpu/findings.html", "cpu/doordrawer.html",
             "cpu/multimodal.html"]
    with Browser(chromium_binary(), width=width, height=900) as browser:
        for page in pages:
            browser.goto(f"{committed_site}/{page}")
            assert browser.errors() == [], page
            assert browser.eval("document.documentElement.scrollWidth <= window.innerWidth"), page
            if width >= 1400:
                assert browser.eval(OVERFLOWING) == [], page
        shot = browser.screenshot(tmp_path / f"tables-{width}.png")
    assert shot.read_bytes().startswith(b"\x89PNG")
