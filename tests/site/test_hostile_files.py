"""Hostile files cost only themselves (issue 47): each refused with a plain message naming it.

Faults injected: a result nested 100,000 deep, a result that is not UTF-8, a result larger than
any real one (a sparse file, so the test writes almost nothing), a manifest of each kind, a
huge submission.toml, and a bundle holding a symbolic link to a file outside it.
"""

import json
import os

import pytest
from site_runs import OUTSIDE

from benchmark.data.manifest import read_manifest
from benchmark.errors import DatasetError
from benchmark.files import JSON_LIMITS
from benchmark.results import check_file
from benchmark.submission import SubmissionError, add, check_bundle
from benchmark.tables.scores import collect


def _deep(path):
    path.write_text("[" * 100_000 + "]" * 100_000)


def _not_utf8(path):
    path.write_bytes(b'{"schema_version": 1, "method": "\xff\xfe"}')


def _huge(path):
    with path.open("wb") as f:
        f.truncate(JSON_LIMITS["result"] + 1)


@pytest.mark.parametrize(("make", "says"), [
    (_deep, "nested too deeply"), (_not_utf8, "not UTF-8"), (_huge, "bytes, over the"),
])
def test_a_hostile_result_is_named_and_the_others_still_count(results, make, says, capsys):
    bad = results / "smoke" / "toy" / "bc" / "seed7.json"
    make(bad)
    result, problems = check_file(bad)
    assert result is None and len(problems) == 1
    assert str(bad) in str(problems[0]) and says in str(problems[0])
    coll = collect(results, "smoke", strict=False)
    assert bad in coll.rejected
    assert sorted(coll.seed_counts("toy", "bc")) == [0, 1]  # the good files are all there
    err = capsys.readouterr().err
    assert "Traceback" not in err and str(bad) in err


@pytest.mark.parametrize("make", [_deep, _not_utf8])
def test_a_hostile_manifest_is_a_dataset_error_naming_it(tmp_path, make):
    path = tmp_path / "manifest.json"
    make(path)
    with pytest.raises(DatasetError, match=f"{path}: unreadable manifest"):
        read_manifest(path)


def test_a_bundle_with_a_link_is_refused_and_nothing_is_copied(bundle, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("outside the bundle")
    (bundle / "smoke" / "toy" / OUTSIDE / "seed9.json").symlink_to(secret)
    _, problems = check_bundle(bundle)
    assert [str(p) for p in problems if "symbolic link" in str(p)] == [
        f"smoke/toy/{OUTSIDE}/seed9.json: a symbolic link: a bundle holds plain files and "
        "folders only"]
    with pytest.raises(SubmissionError, match="symbolic link"):
        add(bundle, tmp_path / "submissions")
    assert not (tmp_path / "submissions").exists() or not os.listdir(tmp_path / "submissions")


def test_a_huge_submission_toml_is_refused_before_it_is_read(bundle):
    with (bundle / "submission.toml").open("ab") as f:
        f.write(b"# " + b"x" * (1 << 20) + b"\n")
    meta, problems = check_bundle(bundle)
    assert meta is None
    assert any("over the 65,536 this file may hold" in str(p) for p in problems)


def test_a_result_that_is_json_but_not_an_object_is_a_schema_problem(results):
    bad = results / "smoke" / "toy" / "bc" / "seed8.json"
    bad.write_text(json.dumps([1, 2, 3]))
    result, problems = check_file(bad)
    assert result is None and "must be a JSON object" in str(problems[0])
