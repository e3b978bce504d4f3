"""A dataset's content id depends on its spec, generator code and packages, not on the git state."""

from benchmark import provenance
from benchmark.data import generate


def test_regenerating_at_another_commit_gives_the_same_bytes(tmp_path, monkeypatch):
    first = generate("toy/reach-v1", out=tmp_path / "a", workers=1)
    other = lambda: "0123456789ab+dirty"  # noqa: E731 - another commit, with local changes
    monkeypatch.setattr(provenance, "code_version", other)
    for module in ("benchmark.data.writer", "benchmark.data.generation"):  # wherever imported
        monkeypatch.setattr(f"{module}.code_version", other, raising=False)
    second = generate("toy/reach-v1", out=tmp_path / "b", workers=1)
    assert [f.sha256 for f in second.files] == [f.sha256 for f in first.files]
    assert second.content_id == first.content_id


def test_changed_generator_code_is_a_different_generator(monkeypatch):
    before = provenance.generator_version("toy")
    provenance.generator_version.cache_clear()
    monkeypatch.setattr(provenance, "GENERATOR_MODULES", provenance.GENERATOR_MODULES[:-1])
    try:
        assert provenance.generator_version("toy") != before
    finally:
        provenance.generator_version.cache_clear()


def test_a_suites_protocol_numbers_are_not_generator_code():
    """Choosing a profile's numbers (e.g. a cpu length) must not change what data regenerate to:
    every domain keeps its suites in ``suites.py``, outside the hashed files, and the hashed
    files hold its env and roller."""
    from benchmark import envs

    for domain in envs.domains():
        name = domain.name
        files = provenance.generator_files(name)
        modules = {domain.env_entry_point.partition(":")[0], domain.roller.partition(":")[0]}
        for module in modules:
            assert any(f.name == module.rpartition(".")[2] + ".py" for f in files), (name, module)
        assert all(f.name != provenance.SUITES_MODULE for f in files)
        for f in files:
            assert "Settings(" not in f.read_text(), f"{f}: protocol numbers in {name}'s generator"
        assert (files[-1].parent / provenance.SUITES_MODULE).is_file(), name
