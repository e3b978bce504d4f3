"""The committed tables are what the committed results render to.

A change to the rendering, or a result file committed without `make tables`, would otherwise
leave `leaderboard/tables/` saying something the results no longer do.
"""

import shutil
from pathlib import Path

import pytest

from benchmark.tables import render

REPO = Path(__file__).resolve().parents[2]
COMMITTED = REPO / "leaderboard" / "tables"
PROFILES = sorted(p.name for p in COMMITTED.iterdir() if p.is_dir()) if COMMITTED.is_dir() else []


@pytest.mark.parametrize("profile", PROFILES)
def test_committed_tables_are_what_the_committed_results_render(profile, tmp_path):
    committed = COMMITTED / profile
    out = tmp_path / profile
    out.mkdir()
    for strip in committed.glob("filmstrip_*.png"):  # made by `rewardless filmstrip`, listed
        shutil.copy(strip, out / strip.name)
    render(profile, REPO / "leaderboard" / "results", tmp_path, curves=False)
    texts = sorted(p.name for p in committed.iterdir() if p.suffix in (".md", ".tex"))
    fresh = sorted(p.name for p in out.iterdir() if p.suffix in (".md", ".tex"))
    assert fresh == texts, f"{committed}: files differ from a fresh render; run make tables"
    stale = [n for n in texts if (out / n).read_text() != (committed / n).read_text()]
    assert not stale, (f"{committed}: {', '.join(stale)} differ from what the committed results "
                       f"render to; run `make tables PROFILE={profile}` and commit them")
