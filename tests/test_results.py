import json

import pytest

from benchmark import protocol
from benchmark.files import write_atomic
from benchmark.results import (
    ResultError,
    RunResult,
    learning_curve,
    load_result,
    parse_result,
    result_path,
    successes,
    task_score,
    write_result,
)
from benchmark.runner.loop import run
from benchmark.runner.plan import plan


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    root = tmp_path_factory.mktemp("res")
    (spec,) = plan("smoke", ["toy"], ["random"], seeds=[0])
    return run(spec, root / "results", root / "work", threads=1)


def test_result_records_provenance_and_raw_outcomes(result_file):
    r = load_result(result_file)
    p = protocol.get("toy", "smoke")
    assert result_file == result_path(result_file.parents[3], "smoke", "toy", "random", None, 0)
    assert r.schema_version == 1 and r.profile == "smoke" and r.method == "random"
    assert r.protocol_hash == p.hash and len(r.config_hash) == 16
    assert r.datasets[0].id == "toy/reach-v1" and len(r.datasets[0].sha256) == 64
    assert r.code_version and "torch" in r.packages and r.hardware["cores"] >= 1
    assert [c.step for c in r.checkpoints] == list(p.checkpoint_steps)
    assert successes(r, "left").shape == (len(p.checkpoint_steps), p.eval_episodes)
    steps, rate = learning_curve(r, "right")
    assert list(steps) == list(p.checkpoint_steps) and rate.shape == steps.shape
    # the score is recomputed from raw episodes of the scored (final) checkpoints only
    scored = [e.success for c in r.checkpoints if c.step in p.scored_steps
              for ev in c.evals if ev.task == "left" for e in ev.episodes]
    assert task_score(r, "left") == pytest.approx(sum(scored) / len(scored))


def test_roundtrip(result_file, tmp_path):
    r = load_result(result_file)
    write_result(r, tmp_path / "x.json")
    assert load_result(tmp_path / "x.json") == r


def _raw(result_file):
    return json.loads(result_file.read_text())


def test_unknown_schema_version_refused(result_file, tmp_path):
    raw = _raw(result_file)
    raw["schema_version"] = 2
    bad = tmp_path / "v2.json"
    bad.write_text(json.dumps(raw))
    with pytest.raises(ResultError, match=r"v2\.json.*schema_version 2 is not supported"):
        load_result(bad)


@pytest.mark.parametrize("mutate, message", [
    (lambda r: r.update(surprise=1), "surprise"),
    (lambda r: r.pop("checkpoints"), "checkpoints"),
    (lambda r: r["checkpoints"].pop(), "checkpoint steps"),
    (lambda r: r["checkpoints"][0]["evals"][0]["episodes"].pop(), "reset seeds"),
    (lambda r: r["checkpoints"][0]["evals"].pop(), "tasks"),
    (lambda r: r["checkpoints"][0]["evals"][0]["episodes"][0].update(success="maybe"), "success"),
    (lambda r: r.update(profile="fast"), "profile"),
])
def test_malformed_results_rejected_naming_the_file(result_file, tmp_path, mutate, message):
    raw = _raw(result_file)
    mutate(raw)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(raw))
    with pytest.raises(ResultError, match="bad.json") as err:
        load_result(bad)
    assert message in str(err.value)


def test_not_json_rejected(tmp_path):
    bad = tmp_path / "seed0.json"
    bad.write_text("{truncated")
    with pytest.raises(ResultError, match="seed0.json"):
        load_result(bad)
    with pytest.raises(ResultError, match="JSON object"):
        parse_result([1, 2], "list.json")


def test_aggregates_are_not_stored(result_file):
    assert not {"score", "mean", "success_rate"} & set(RunResult.model_fields)
    assert "\"score\"" not in result_file.read_text()


def test_atomic_write_leaves_no_temp_files(tmp_path):
    target = tmp_path / "a" / "seed0.json"
    write_atomic(target, "one")
    write_atomic(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in target.parent.iterdir()] == ["seed0.json"]


def test_committed_json_schema_is_current_and_validates(result_file):
    import jsonschema

    from benchmark.results import SCHEMA_FILE, json_schema

    assert SCHEMA_FILE.read_text() == json_schema(), "regenerate with benchmark.results.json_schema"
    schema = json.loads(SCHEMA_FILE.read_text())
    jsonschema.validate(_raw(result_file), schema)
    raw = _raw(result_file)
    raw["schema_version"] = 2
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(raw, schema)


# ------------------------------------------------------------------------- results.check


def _moved(result_file, tmp_path, mutate=None, rel=None):
    """A copy of the result, optionally changed and filed elsewhere, under a fresh root."""
    raw = json.loads(result_file.read_text())
    if mutate is not None:
        mutate(raw)
    rel = rel or result_file.relative_to(result_file.parents[3])
    path = tmp_path / "results" / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(raw))
    return path


def _codes(path):
    from benchmark.results import check_file

    return sorted({p.code for p in check_file(path)[1]})


def test_check_passes_a_fresh_result_and_every_committed_one(result_file):
    from benchmark.results import RESULTS_ROOT, check_file

    assert check_file(result_file)[1] == []
    committed = sorted(p for p in RESULTS_ROOT.rglob("seed*.json") if "history" not in p.parts)
    assert committed
    # every committed result is valid (stale ones, made under an older config, are history)
    problems = {str(p): [x for x in check_file(p)[1] if x.code != "stale"] for p in committed}
    assert {p: x for p, x in problems.items() if x} == {}


def _set(key, value):
    def mutate(raw):
        raw[key] = value
    return mutate


def _bump_protocol(raw):
    raw["protocol"]["source"] = "an older protocol"
    raw["protocol_hash"] = protocol.protocol_hash(raw["protocol"])


def _retune(raw):
    from benchmark.agent import hash_config_dict

    raw["config"]["unused_knob"] = 1
    raw["config_hash"] = hash_config_dict(raw["config"])


@pytest.mark.parametrize("mutate, rel, codes", [
    (None, "smoke/toy/bc/seed0.json", ["path"]),                 # filed under another method
    (None, "smoke/toy/random/seed1.json", ["path"]),             # ... another seed
    (_set("seed", 7), "smoke/toy/random/seed7.json", ["protocol"]),  # not a protocol seed
    (_set("task", "left"), "smoke/toy/random/left/seed0.json", ["protocol"]),  # multitask suite
    (_set("method", "bc"), "smoke/toy/bc/seed0.json", ["name"]),  # a reference name, taken
    (_set("method", "Evil|<b>"), None, ["name"]),                 # markup or a path in a name
    (_set("config_hash", "0" * 16), None, ["config"]),            # hash does not match content
    (_set("protocol_hash", "0" * 16), None, ["protocol"]),
    (_bump_protocol, None, ["stale"]),                            # valid, but an older protocol
    (_retune, None, ["stale"]),                                   # ... or another config
])
def test_check_finds_each_injected_fault(result_file, tmp_path, mutate, rel, codes):
    assert _codes(_moved(result_file, tmp_path, mutate, rel)) == codes


def test_check_rejects_datasets_the_protocol_does_not_name(result_file, tmp_path):
    def other_data(raw):
        raw["datasets"][0]["id"] = "doordrawer/multitask-v1"
        raw["datasets"][0]["sha256"] = "not-a-sha"
    problems = __import__("benchmark.results", fromlist=["x"]).check_file(
        _moved(result_file, tmp_path, other_data))[1]
    assert [p.code for p in problems] == ["dataset", "dataset"]
    assert "not one of the protocol's ['toy/reach-v1']" in problems[0].message


def test_plan_reruns_what_check_rejects(result_file, tmp_path):
    from benchmark.runner.plan import pending

    (spec,) = plan("smoke", ["toy"], ["random"], seeds=[0])
    root = tmp_path / "results"
    _moved(result_file, tmp_path)
    assert pending([spec], root) == []
    _moved(result_file, tmp_path, _set("config_hash", "0" * 16))
    assert pending([spec], root) == [spec]


def _episode(**change):
    def mutate(raw):
        raw["checkpoints"][0]["evals"][0]["episodes"][0].update(change)
    return mutate


@pytest.mark.parametrize("mutate, code", [
    (_episode(success=1), "schema"),                          # not a JSON boolean
    (_episode(success="yes"), "schema"),
    (_episode(success=True, first_success=None), "schema"),   # a success with no success step
    (_episode(success=True, first_success=25, length=20), "schema"),
    (_episode(length=-1), "schema"),
    (_episode(length=999), "protocol"),                       # longer than a toy episode
])
def test_check_rejects_forged_episode_records(result_file, tmp_path, mutate, code):
    assert _codes(_moved(result_file, tmp_path, mutate)) == [code]
