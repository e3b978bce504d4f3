"""Per-suite, per-profile config override files (benchmark.configs), as the baselines use them."""

from __future__ import annotations

import dataclasses
import importlib.resources

import pytest

from baselines import CONFIGS
from benchmark import configs
from benchmark.agent import Method, config_hash, load_method, methods
from benchmark.agent import run_config as resolve
from benchmark.configs import ConfigFileError, build

CQL_METHODS = [n for n in methods()
               if "cql" in {f.name for f in dataclasses.fields(load_method(n).config)}]


@pytest.fixture
def config_dir(tmp_path, monkeypatch):
    """Override files of the baselines read from `tmp_path` instead of baselines/configs."""
    monkeypatch.setattr(configs, "override_file",
                        lambda package, suite, profile: tmp_path / f"{suite}-{profile}.toml")
    configs._read.cache_clear()
    yield tmp_path
    configs._read.cache_clear()


def test_every_committed_file_resolves_for_every_method():
    files = sorted(p for p in importlib.resources.files(CONFIGS).iterdir()
                   if p.name.endswith(".toml"))
    assert files, "no override files committed"
    for path in files:
        suite, _, profile = path.name.removesuffix(".toml").rpartition("-")
        for name in methods():
            m = load_method(name)
            assert isinstance(resolve(m, suite, profile), m.config)


def test_cpu_doordrawer_shrinks_every_cql_method_alike():
    assert {"cuds", "uds", "cds", "no-sharing", "vice"} <= set(CQL_METHODS)
    for name in CQL_METHODS:
        cfg = resolve(load_method(name), "doordrawer", "cpu")
        assert cfg.cql.num_samples == 4
        assert cfg.cql.hidden_dims == (256, 256)  # a tuple, as the default
        assert cfg.cql.critic_matmul_dtype == "float32"  # fixed numerics (issue 44)
        assert cfg.cql.discount == 0.99  # untouched fields keep the paper's value
    rce = resolve(load_method("rce"), "doordrawer", "cpu").rce.cql
    assert (rce.num_samples, rce.hidden_dims) == (4, (256, 256))
    # [all.cql] reaches top-level `cql` fields only: RCE keeps float32 critics, fixed entropy
    assert rce.critic_matmul_dtype == "float32" and not rce.auto_entropy


def test_profile_without_a_file_gets_paper_defaults_and_hash_differs():
    m = load_method("cuds")
    assert resolve(m, "doordrawer", "paper") == m.build_config()
    assert config_hash(resolve(m, "doordrawer", "cpu")) != config_hash(m.build_config())


def test_a_method_reads_only_its_own_package():
    m = load_method("cuds")
    mine = dataclasses.replace(m, configs=None)
    assert resolve(mine, "doordrawer", "cpu") == m.build_config()


@pytest.mark.parametrize("text, match", [
    ("[all.cql]\nnum_sampels = 4\n", "no field 'num_sampels'"),
    ("[all.cqll]\nnum_samples = 4\n", r"\[all\] key\(s\) \['cqll'\]"),
    ("[methods.cudz]\nbatch_size = 4\n", r"method\(s\) \['cudz'\] that do not read"),
    ("[everything]\nx = 1\n", "unknown table"),
    ("[all]\ncql = 3\n", "table of settings"),
    ("[all.cql]\nhidden_dims = 256\n", r"\[all\].*cql\.hidden_dims: Input should be a valid array"),
    ("[methods.cuds]\nbatch_size = 2.5\n", r"\[methods.cuds\].*batch_size: .*valid integer"),
    ("[methods.cuds]\nbatch_size = \"256\"\n", r"batch_size: .*valid integer.*'256'"),
    ("[methods.vice.cql]\nauto_entropy = 1\n", r"cql\.auto_entropy: .*valid boolean"),
    ("[methods.cuds]\nbatch_size = { x = 1 }\n", "single setting, got a table"),
    ("[all.cql\n", "not valid TOML"),
])
def test_bad_file_names_file_key_and_problem(config_dir, text, match):
    (config_dir / "doordrawer-smoke.toml").write_text(text)
    with pytest.raises(ConfigFileError, match=match) as err:
        resolve(load_method("cuds"), "doordrawer", "smoke")
    assert "doordrawer-smoke.toml" in str(err.value)


def test_method_table_applies_to_that_method_only(config_dir):
    (config_dir / "doordrawer-smoke.toml").write_text("[methods.cuds]\npercentile = 25.0\n")
    assert resolve(load_method("cuds"), "doordrawer", "smoke").percentile == 25.0
    assert resolve(load_method("uds"), "doordrawer", "smoke") == load_method("uds").build_config()


def test_method_table_refines_all_key_by_key(config_dir):
    (config_dir / "doordrawer-smoke.toml").write_text(
        "[all.cql]\nnum_samples = 4\ndiscount = 0.9\n[methods.cuds.cql]\nnum_samples = 8\n")
    cuds = resolve(load_method("cuds"), "doordrawer", "smoke")
    uds = resolve(load_method("uds"), "doordrawer", "smoke")
    assert (cuds.cql.num_samples, cuds.cql.discount) == (8, 0.9)
    assert (uds.cql.num_samples, uds.cql.discount) == (4, 0.9)


def test_build_nested_tuples_and_int_for_float():
    cls = load_method("cuds").config
    out = build(cls, ({"cql": {"hidden_dims": [64], "cql_alpha": 1}, "batch_size": 8}, "here"))
    assert out.cql.hidden_dims == (64,) and out.batch_size == 8
    assert isinstance(out.cql.cql_alpha, float)
    assert cls().batch_size == 256


def test_outside_method_cannot_take_a_reference_name():
    from benchmark.agent import method

    @dataclasses.dataclass(frozen=True)
    class C:
        x: int = 1

    with pytest.raises(ValueError, match="belongs to the installed method baselines.cuds:make"):
        method(name="cuds", config=C)(lambda c, s: None)
    with pytest.raises(ValueError, match="must match"):
        method(name="../evil", config=C)
    assert isinstance(method(name="test-outside", config=C)(lambda c, s: None), Method)


def test_no_reduced_profile_pretrains_at_the_papers_scale():
    """A smoke or cpu run of a method with a pretraining phase (ACL) must not spend hours in it:
    every suite's reduced profile shrinks it (the paper's 200k steps took ~10 h on one core)."""
    from benchmark import protocol

    limits = {"smoke": 1_000, "ci": 1_000, "cpu": 20_000}
    pretraining = [n for n in methods()
                   if "representation" in {f.name for f in dataclasses.fields(
                       load_method(n).config)}]
    assert pretraining  # ACL
    for suite, record in protocol.suites().items():
        for profile in record.profiles:
            if profile == "paper":
                continue
            for name in pretraining:
                steps = resolve(load_method(name), suite, profile).representation.steps
                assert steps <= limits[profile], (name, suite, profile, steps)


def test_every_field_named_like_an_implied_one_is_that_field():
    """`IMPLIED_FIELDS` drop by name at any depth: each such name must mean what it says."""
    from baselines.components.encoders import ENCODERS
    from benchmark.agent import IMPLIED_FIELDS, config_to_dict, load_method, methods, run_config
    from benchmark.protocol import suites

    def walk(node, path):
        for key, value in node.items():
            if isinstance(value, dict):
                yield from walk(value, f"{path}.{key}")
            elif key in IMPLIED_FIELDS:
                yield f"{path}.{key}", key, value

    seen = 0
    for name in methods():
        m = load_method(name)
        for suite, s in suites().items():
            for profile in s.profiles:
                for where, key, value in walk(config_to_dict(run_config(m, suite, profile)),
                                              f"{name}@{suite}/{profile}"):
                    seen += 1
                    assert type(value) is type(IMPLIED_FIELDS[key]), where
                    if key == "encoder":
                        assert value in ENCODERS, where
    assert seen > 0


@pytest.mark.parametrize("profile", ["cpu", "paper"])
def test_the_two_antmaze_suites_share_one_setting(profile):
    import tomllib
    from pathlib import Path

    folder = Path(__file__).resolve().parents[1] / "baselines" / "configs"
    medium, large = (tomllib.loads((folder / f"antmaze-{m}-{profile}.toml").read_text())
                     for m in ("medium", "large"))
    assert medium == large
