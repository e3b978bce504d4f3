"""Data that cannot rot: flipped bytes, swapped shards and forged manifests are caught, and the
documented repair (regenerate) repairs instead of blessing the damage."""

import json

import pytest

from benchmark.data import generate, load, verify
from benchmark.data.manifest import read_manifest, write_manifest
from benchmark.data.reader import read_shard
from benchmark.errors import DatasetError

pytest_plugins = ["tests.data.conftest"]

DID = "fake/tiny-v1"


def _first_chunk(path):
    """The index record of a shard's first chunk (its offset and length)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return make_reader(f).get_summary().chunk_indexes[0]


def _flip(path, at=None):
    """Flip one bit: in the middle of the first chunk's records by default."""
    if at is None:
        chunk = _first_chunk(path)
        at = chunk.chunk_start_offset + chunk.chunk_length // 2
    data = bytearray(path.read_bytes())
    data[at] ^= 0x01
    path.write_bytes(bytes(data))


def _rehash(folder):
    """What a forger (or a careless repair) does: recompute every sha256 into the manifest."""
    from benchmark.data.download import sha256_file

    m = read_manifest(folder / "manifest.json")
    files = [f.model_copy(update={"sha256": sha256_file(folder / f.path),
                                  "bytes": (folder / f.path).stat().st_size}) for f in m.files]
    write_manifest(m.model_copy(update={"files": files}), folder / "manifest.json")


def test_a_flipped_byte_with_a_recomputed_checksum_fails_its_crc(fake_datasets):
    _, cache = fake_datasets
    m = generate(DID)
    folder = cache / DID
    shard = folder / m.files[0].path
    _flip(shard)
    _rehash(folder)
    with pytest.raises(DatasetError, match=str(shard)):
        load(DID)
    report = verify(DID)
    assert not report.ok and any(str(shard) in p for p in report.problems)


def test_swapped_shards_with_recomputed_checksums_are_refused(fake_datasets):
    _, cache = fake_datasets
    m = generate(DID)
    folder = cache / DID
    a, b = folder / m.files[0].path, folder / m.files[1].path
    da, db = a.read_bytes(), b.read_bytes()
    a.write_bytes(db)
    b.write_bytes(da)
    _rehash(folder)
    with pytest.raises(DatasetError, match="renamed or swapped"):
        load(DID)
    assert not verify(DID).ok


def test_a_forged_fingerprint_is_recomputed_not_trusted(fake_datasets):
    _, cache = fake_datasets
    generate(DID)
    path = cache / DID / "manifest.json"
    raw = json.loads(path.read_text())
    task = next(iter(raw["fingerprint"]["per_task"]))
    raw["fingerprint"]["per_task"][task]["success_rate"] = 0.99
    path.write_text(json.dumps(raw))
    report = verify(DID)
    assert not report.ok
    assert any("fingerprint is not that of its shards" in p for p in report.problems)


def test_verify_finds_a_flip_in_bytes_no_query_reads(fake_datasets):
    _, cache = fake_datasets
    m = generate(DID)
    folder = cache / DID
    shard = folder / m.files[0].path
    chunk = _first_chunk(shard)
    _flip(shard, at=chunk.chunk_start_offset + chunk.chunk_length + 20)  # its message index
    _rehash(folder)
    report = verify(DID)
    assert not report.ok and any("damaged MCAP data" in p for p in report.problems)


def test_verify_of_one_file_checks_it_against_its_manifest(fake_datasets):
    _, cache = fake_datasets
    m = generate(DID)
    shard = cache / DID / m.files[1].path
    assert verify(shard).ok
    _flip(shard)
    report = verify(shard)
    assert not report.ok and any("sha256" in p for p in report.problems)


def test_regeneration_repairs_a_damaged_shard_instead_of_keeping_it(fake_datasets):
    _, cache = fake_datasets
    good = generate(DID)
    folder = cache / DID
    shard = folder / good.files[0].path
    _flip(shard)
    (folder / "manifest.json").unlink()  # the documented repair: regenerate
    again = generate(DID)
    assert [f.sha256 for f in again.files] == [f.sha256 for f in good.files]
    assert verify(DID).ok
    read_shard(shard, dataset_id=DID)  # the repaired file reads
