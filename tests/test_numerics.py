"""Numerics are part of the experiment: fixed by the config, recorded, compared (issue 44)."""

import json

import pytest
import torch

from benchmark import numerics, protocol
from benchmark.agent import (
    config_hash,
    config_to_dict,
    hash_config_dict,
    load_method,
    methods,
    run_config,
)
from benchmark.numerics import NumericsError
from benchmark.results import check_file, load_result
from benchmark.runner.loop import run
from benchmark.runner.plan import plan


def test_no_reference_profile_lets_the_machine_choose_the_dtype():
    for name in methods():
        method = load_method(name)
        for suite in protocol.suites():
            for profile in protocol.PROFILES:
                cfg = config_to_dict(run_config(method, suite, profile))
                assert set(numerics.matmul_dtypes(cfg)) <= set(numerics.DTYPES), (
                    name, suite, profile)


def test_cpu_identity_names_more_than_the_marketing_name():
    ident = numerics.cpu_identity()
    assert set(ident) == {"vendor", "family", "model", "stepping", "name", "flags"}
    assert set(ident["flags"].split()) <= set(numerics.KERNEL_FLAGS)


@pytest.fixture(scope="module")
def cql_result(tmp_path_factory):
    root = tmp_path_factory.mktemp("num")
    (spec,) = plan("smoke", ["toy"], ["no-sharing"], seeds=[0])
    return run(spec, root / "results", root / "work", threads=1)


def test_a_result_records_its_numerics_and_hardware(cql_result):
    r = load_result(cql_result)
    assert r.numerics == numerics.of_run(r.config)
    assert r.numerics["matmul_dtype"] == "float32"
    assert r.numerics["torch"] == torch.__version__
    assert r.hardware["cpu_id"].startswith(numerics.cpu_identity()["vendor"])
    assert check_file(cql_result)[1] == []


def _as_auto(raw, bf16_by_checkpoint):
    """The result as the retired "auto" setting wrote it: config "auto", the choice per chunk."""
    def walk(d):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v)
            elif k == numerics.DTYPE_FIELD:
                d[k] = "auto"
    walk(raw["config"])
    raw["config_hash"] = hash_config_dict(raw["config"])
    raw["numerics"] = None
    for c, v in zip(raw["checkpoints"], bf16_by_checkpoint, strict=True):
        if v is None:
            c["train"].pop(numerics.AUTO_STAT, None)
        else:
            c["train"][numerics.AUTO_STAT] = v
    return raw


@pytest.mark.parametrize("choices, problem", [
    ("0", None),                                # auto ran float32: the current config's numerics
    ("1", "made with config"),                  # auto ran bfloat16: another setting, stale
    ("01", "mixed numerics: float32 from step"),  # resumed on another machine: never scored
    ("-", "does not record what it chose"),
])
def test_a_retired_auto_result_counts_as_what_it_ran(cql_result, tmp_path, choices, problem):
    raw = json.loads(cql_result.read_text())
    n = len(raw["checkpoints"])
    values = {"0": [0.0] * n, "1": [1.0] * n, "-": [None] * n,
              "01": [0.0] * (n - 1) + [1.0]}[choices]
    path = tmp_path / cql_result.relative_to(cql_result.parents[3])
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(_as_auto(raw, values)))
    problems = check_file(path)[1]
    if problem is None:
        assert problems == []
        assert numerics.label(load_result(path)) == "float32"
    else:
        assert [p.code for p in problems] == ["stale"]
        assert problem in problems[0].message


def test_recorded_numerics_must_agree_with_the_config(cql_result, tmp_path):
    raw = json.loads(cql_result.read_text())
    raw["numerics"]["matmul_dtype"] = "bfloat16"
    path = tmp_path / cql_result.relative_to(cql_result.parents[3])
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(raw))
    assert [p.code for p in check_file(path)[1]] == ["numerics"]


def test_a_resume_under_other_numerics_refuses_naming_both(tmp_path):
    (spec,) = plan("smoke", ["toy"], ["bc"], seeds=[0])
    cfg = run_config(load_method(spec.target), spec.suite, spec.profile)
    work = tmp_path / "work"
    ckpt = spec.result_path(work).with_suffix(".pt")
    ckpt.parent.mkdir(parents=True)
    here = numerics.of_run(config_to_dict(cfg))
    made = {**here, "matmul_dtype": "bfloat16", "isa": "x86_64 avx2 fma"}
    torch.save({"protocol_hash": protocol.get(spec.suite, spec.profile).hash,
                "config_hash": config_hash(cfg), "covers": [], "numerics": made, "step": 20,
                "agent": {}}, ckpt)
    with pytest.raises(NumericsError) as err:
        run(spec, tmp_path / "results", work, threads=1)
    message = str(err.value)
    assert str(ckpt) in message and "bfloat16" in message and here["isa"] in message
    assert "matmul_dtype: bfloat16 -> float32" in message
    assert ckpt.exists() and not spec.result_path(tmp_path / "results").exists()
