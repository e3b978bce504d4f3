"""Per-suite, per-profile config override files (baselines/configs)."""

from __future__ import annotations

import dataclasses

import pytest

import baselines.configs as configs
from baselines.configs import ConfigFileError, apply, resolve
from baselines.registry import METHODS
from benchmark.agent import Method, config_hash, load_method

CQL_METHODS = [n for n, t in METHODS.items()
               if "cql" in {f.name for f in dataclasses.fields(load_method(t).config)}]


def test_every_committed_file_resolves_for_every_method():
    files = sorted(configs.HERE.glob("*.toml"))
    assert files, "no override files committed"
    for path in files:
        suite, _, profile = path.stem.rpartition("-")
        for name in METHODS:
            m = load_method(name)
            assert isinstance(resolve(m, suite, profile), m.config)


def test_cpu_doordrawer_shrinks_every_cql_method_alike():
    assert {"cuds", "uds", "cds", "no-sharing", "vice"} <= set(CQL_METHODS)
    for name in CQL_METHODS:
        cfg = resolve(load_method(name), "doordrawer", "cpu")
        assert cfg.cql.num_samples == 4
        assert cfg.cql.hidden_dims == (256, 256)  # a tuple, as the default
        assert cfg.cql.critic_matmul_dtype == "bfloat16"
        assert cfg.cql.discount == 0.99  # untouched fields keep the paper's value
    rce = resolve(load_method("rce"), "doordrawer", "cpu").rce.cql
    assert (rce.num_samples, rce.hidden_dims) == (4, (256, 256))
    # [all.cql] reaches top-level `cql` fields only: RCE keeps float32 critics, fixed entropy
    assert rce.critic_matmul_dtype == "float32" and not rce.auto_entropy


def test_profile_without_a_file_gets_paper_defaults_and_hash_differs():
    m = load_method("cuds")
    assert resolve(m, "doordrawer", "paper") == m.build_config()
    assert config_hash(resolve(m, "doordrawer", "cpu")) != config_hash(m.build_config())


def test_outside_namesake_is_not_overridden():
    m = load_method("cuds")
    outside = Method(name="cuds", make=lambda c, s: None, config=m.config, data=m.data)
    assert resolve(outside, "doordrawer", "cpu") == m.build_config()


@pytest.mark.parametrize("text, match", [
    ("[all.cql]\nnum_sampels = 4\n", "no field 'num_sampels'"),
    ("[all.cqll]\nnum_samples = 4\n", r"\[all\] key\(s\) \['cqll'\]"),
    ("[methods.cudz]\nbatch_size = 4\n", "unregistered method"),
    ("[everything]\nx = 1\n", "unknown table"),
    ("[all]\ncql = 3\n", "table of settings"),
    ("[all.cql\n", "not valid TOML"),
])
def test_bad_file_names_file_and_problem(tmp_path, monkeypatch, text, match):
    monkeypatch.setattr(configs, "HERE", tmp_path)
    (tmp_path / "doordrawer-smoke.toml").write_text(text)
    with pytest.raises(ConfigFileError, match=match) as err:
        resolve(load_method("cuds"), "doordrawer", "smoke")
    if "TOML" not in match:
        assert "doordrawer-smoke.toml" in str(err.value)


def test_method_table_applies_to_that_method_only(tmp_path, monkeypatch):
    monkeypatch.setattr(configs, "HERE", tmp_path)
    (tmp_path / "doordrawer-smoke.toml").write_text("[methods.cuds]\npercentile = 25.0\n")
    assert resolve(load_method("cuds"), "doordrawer", "smoke").percentile == 25.0
    assert resolve(load_method("uds"), "doordrawer", "smoke") == load_method("uds").build_config()


def test_apply_nested_and_tuples():
    cfg = load_method("cuds").build_config()
    out = apply(cfg, {"cql": {"hidden_dims": [64]}, "batch_size": 8}, "here")
    assert out.cql.hidden_dims == (64,) and out.batch_size == 8 and cfg.batch_size == 256
