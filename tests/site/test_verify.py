"""Verified submissions (issue 47): each agent's final evaluation replayed, episode by episode.

Faults injected: a result whose recorded episodes were edited after the run, a bundle whose
agent is missing, an agent file with a flipped byte, and method source that changed.
"""

import json

import pytest
from site_runs import OUTSIDE

from benchmark.cli import main
from benchmark.submission import add, check_bundle, verification_status
from benchmark.tables.site import build
from benchmark.verify import AGENTS, SOURCE, pack, verify


@pytest.fixture
def packed(bundle, toy_runs):
    pack(bundle, work_root=toy_runs.parent / "work")
    return bundle


def test_a_packed_bundle_passes_check_and_every_result_verifies(packed, capsys):
    assert list((packed / AGENTS).rglob("seed*.pt")) and list((packed / SOURCE).rglob("*.py"))
    assert check_bundle(packed)[1] == []
    assert main(["submit", "verify", str(packed)]) == 0
    out = capsys.readouterr()
    assert "2 verified" in out.err
    report = json.loads((packed / "verification.json").read_text())
    assert {v["status"] for v in report["files"].values()} == {"verified"}
    assert verification_status(packed) == "verified"


def test_an_edited_result_fails_naming_the_episode(packed):
    path = packed / "smoke" / "toy" / OUTSIDE / "seed0.json"
    raw = json.loads(path.read_text())
    episode = raw["checkpoints"][-1]["evals"][0]["episodes"][0]
    episode["success"] = not episode["success"]
    episode["first_success"] = None if not episode["success"] else 0
    path.write_text(json.dumps(raw))
    outcomes = verify(packed)
    bad = outcomes[f"smoke/toy/{OUTSIDE}/seed0.json"]
    assert bad["status"] == "failed" and f"reset seed {episode['reset_seed']}" in bad["detail"]
    assert outcomes[f"smoke/toy/{OUTSIDE}/seed1.json"]["status"] == "verified"
    assert verification_status(packed) == "failed"


def test_a_missing_agent_is_unverified_and_a_damaged_one_fails(packed):
    agents = sorted((packed / AGENTS).rglob("seed*.pt"))
    agents[0].unlink()
    raw = bytearray(agents[1].read_bytes())
    raw[len(raw) // 2] ^= 0x01
    agents[1].write_bytes(bytes(raw))
    outcomes = verify(packed)
    states = sorted(o["status"] for o in outcomes.values())
    assert states == ["failed", "unverified"]
    assert any("is damaged" in o["detail"] for o in outcomes.values())


def test_changed_method_source_fails(packed):
    module = next((packed / SOURCE).rglob("method.py"))
    module.write_text(module.read_text() + "\n# edited after the runs\n")
    outcomes = verify(packed)
    assert {o["status"] for o in outcomes.values()} == {"failed"}
    assert all("not the code that trained" in o["detail"] for o in outcomes.values())


def test_the_site_marks_submissions_verified_or_not(packed, results, tmp_path):
    verify(packed)
    subs = tmp_path / "submissions"
    add(packed, subs, results)
    assert (subs / OUTSIDE / "verification.json").is_file()
    build(results, tmp_path / "site", subs)
    page = (tmp_path / "site" / "smoke" / "toy.html").read_text()
    assert 'data-verification="verified"' in page
    (subs / OUTSIDE / "verification.json").unlink()
    build(results, tmp_path / "site2", subs)
    assert 'data-verification="unverified"' in (tmp_path / "site2" / "smoke" / "toy.html"
                                                ).read_text()
