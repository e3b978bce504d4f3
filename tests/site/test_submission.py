"""``rewardless submit check/add``: every problem named by file; adding is all or nothing."""

import json

import pytest
from site_runs import OUTSIDE

from benchmark.cli import main
from benchmark.submission import META_FILE, SubmissionError, add, check_bundle
from benchmark.tables.scores import Source, collect


def _run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_valid_bundle_passes(bundle, capsys):
    meta, problems = check_bundle(bundle)
    assert problems == [] and meta.method == OUTSIDE
    code, out, _ = _run(capsys, "submit", "check", bundle)
    assert code == 0 and "ok, 2 result files" in out


def test_every_problem_is_one_line_naming_its_file(bundle, capsys):
    result_dir = bundle / "smoke" / "toy" / OUTSIDE
    unsourced = json.loads((result_dir / "seed0.json").read_text())
    unsourced["method_source"] = None
    (result_dir / "seed0.json").write_text(json.dumps(unsourced))
    tampered = json.loads((result_dir / "seed1.json").read_text())
    tampered["protocol"]["train_steps"] += 1  # no longer hashes to the recorded protocol_hash
    (result_dir / "seed1.json").write_text(json.dumps(tampered))
    (bundle / "notes.txt").write_text("stray")
    (bundle / META_FILE).write_text('method = "bc"\ndescription = "x"\n')
    code, _, err = _run(capsys, "submit", "check", bundle)
    assert code == 2
    lines = err.splitlines()
    toml = f"{bundle / META_FILE}: "
    assert any(line.startswith(toml) and "contact" in line for line in lines)
    assert any(line.startswith(str(result_dir / "seed0.json")) and "no method_source" in line
               for line in lines)
    assert any(line.startswith(str(result_dir / "seed1.json")) and "protocol" in line
               for line in lines)
    assert any(line.startswith(str(bundle / "notes.txt")) for line in lines)
    assert "nothing was added" in lines[-1]


def test_a_reference_name_or_a_stale_result_is_refused(bundle):
    (bundle / META_FILE).write_text('method = "bc"\ndescription = "x"\ncontact = "a@b.org"\n')
    _, problems = check_bundle(bundle)
    files = {p.file: p.message for p in problems}
    assert "installed reference method" in files[META_FILE]
    assert "but submission.toml says 'bc'" in files[f"smoke/toy/{OUTSIDE}/seed0.json"]
    raw = json.loads((bundle / "smoke/toy" / OUTSIDE / "seed0.json").read_text())
    raw["method_source"] = "0" * 64  # the method's source changed since: a stale result
    (bundle / "smoke/toy" / OUTSIDE / "seed0.json").write_text(json.dumps(raw))
    _, problems = check_bundle(bundle)
    assert any(p.message.startswith("stale:") for p in problems)


def test_metadata_is_strict(bundle):
    (bundle / META_FILE).write_text(f'method = "{OUTSIDE}"\ndescription = "x"\n'
                                    'contact = "javascript:alert(1)"\nurl = 3\nextra = 1\n')
    _, problems = check_bundle(bundle)
    (meta_problem,) = [p for p in problems if p.file == META_FILE]
    for word in ("contact", "url", "extra"):
        assert word in meta_problem.message


def test_add_copies_atomically_then_rebuilds_the_site(bundle, results, tmp_path, capsys):
    subs, site = tmp_path / "submissions", tmp_path / "site"
    code, out, _ = _run(capsys, "submit", "add", bundle, "--submissions", subs, "--results",
                        results, "--out", site)
    assert code == 0, out
    assert sorted(p.relative_to(subs).as_posix() for p in subs.rglob("*") if p.is_file()) == [
        f"{OUTSIDE}/smoke/toy/{OUTSIDE}/seed0.json", f"{OUTSIDE}/smoke/toy/{OUTSIDE}/seed1.json",
        f"{OUTSIDE}/{META_FILE}"]
    assert 'class="submission"' in (site / "smoke" / "toy.html").read_text()
    coll = collect([Source(results), Source(subs / OUTSIDE, "submission")], "smoke")
    assert coll.origins[("toy", OUTSIDE)] == "submission" and coll.origins[("toy", "bc")] == \
        "results"
    code, _, err = _run(capsys, "submit", "add", bundle, "--submissions", subs, "--results",
                        results, "--out", site)
    assert code == 2 and "already submitted" in err


def test_a_failed_copy_leaves_nothing_behind(bundle, tmp_path, monkeypatch):
    subs = tmp_path / "submissions"

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr("benchmark.submission.shutil.copyfile", broken)
    with pytest.raises(OSError, match="disk full"):
        add(bundle, subs)
    assert list(subs.iterdir()) == []  # no half-written submission, no temp folder


def test_an_invalid_bundle_is_not_added(bundle, tmp_path):
    (bundle / META_FILE).unlink()
    with pytest.raises(SubmissionError, match="submission.toml: missing"):
        add(bundle, tmp_path / "submissions")
    assert not (tmp_path / "submissions").exists()


def test_collect_rejects_a_run_two_roots_supply(results):
    coll = collect([Source(results), Source(results, "submission")], "smoke", strict=False)
    assert len(coll.rejected) == 4  # 2 methods x 2 seeds, each the same run as the first root's
    assert all("the same run as" in str(p[0]) for p in coll.rejected.values())
    assert set(coll.origins.values()) == {"results"}
