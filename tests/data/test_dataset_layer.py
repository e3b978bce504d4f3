import json
import shutil

import numpy as np
import pytest

from benchmark.data import format as fmt
from benchmark.data import generate, load, verify, views
from benchmark.data import generation as gen
from benchmark.data import reader as reader_mod
from benchmark.data.catalog import get, publish_reference
from benchmark.data.manifest import read_manifest
from benchmark.data.writer import write_shard
from benchmark.errors import CacheDirError, DatasetError


def test_generation_is_deterministic(fake_datasets, tmp_path):
    a = generate("fake/tiny-v1", out=tmp_path / "a")
    b = generate("fake/tiny-v1", out=tmp_path / "b")
    assert [f.sha256 for f in a.files] == [f.sha256 for f in b.files]
    assert len(a.files) == 3  # 3 episodes -> 2 shards, 2 episodes -> 1 shard
    assert a.fingerprint.episodes == 5


def test_views_give_exactly_their_labels(fake_datasets):
    generate("fake/tiny-v1")
    un = load("fake/tiny-v1", views.unlabeled())
    assert un.rewards is None and un.reward_mask is None
    oracle = load("fake/tiny-v1", "oracle")
    assert oracle.rewards.shape == (len(un), 4)
    own = load("fake/tiny-v1", views.labeled("door-open"))
    door = un.task_ids == 0
    np.testing.assert_array_equal(own.reward_mask, door)
    assert np.isnan(own.rewards[~door]).all()
    np.testing.assert_array_equal(own.rewards[door], oracle.rewards[door, 0])
    every = load("fake/tiny-v1", views.labeled())
    np.testing.assert_array_equal(every.rewards, oracle.rewards[np.arange(len(un)), un.task_ids])
    for field in ("observations", "actions", "next_observations", "task_ids", "episode_ids"):
        np.testing.assert_array_equal(getattr(un, field), getattr(every, field))


def test_unlabeled_view_never_reads_oracle_topic(fake_datasets, monkeypatch):
    generate("fake/tiny-v1")
    real = reader_mod.read_shard
    seen = []

    def spy(path, *, oracle=False, images=False, **kwargs):
        seen.append(oracle)
        return real(path, oracle=oracle, images=images, **kwargs)

    monkeypatch.setattr("benchmark.data.loader.read_shard", spy)
    load("fake/tiny-v1", "unlabeled")
    assert seen and not any(seen)


def test_episode_boundaries_and_counts(fake_datasets):
    manifest = generate("fake/tiny-v1")
    t = load("fake/tiny-v1", "unlabeled")
    assert len(t) == manifest.fingerprint.transitions
    assert t.observations.dtype == np.float32 and t.observations.flags.c_contiguous
    same_ep = t.episode_ids[1:] == t.episode_ids[:-1]
    np.testing.assert_array_equal(t.next_observations[:-1][same_ep], t.observations[1:][same_ep])
    # each episode ends with exactly one truncation, at its last row
    last = np.r_[~same_ep, True]
    np.testing.assert_array_equal(t.truncated, last)
    assert not t.terminated.any()
    counts = np.bincount(t.task_ids, minlength=4)
    for task, stats in manifest.fingerprint.per_task.items():
        assert counts[t.tasks.index(task)] == stats.transitions


def test_images_round_trip_and_index(fake_datasets):
    generate("fake/img-v1")
    t = load("fake/img-v1", "unlabeled")
    assert t.images.dtype == np.uint8 and t.images.shape[1:] == (8, 8, 3)
    assert len(t.images) == len(t) + t.episode_ids.max() + 1  # T+1 frames per episode
    np.testing.assert_array_equal(t.next_image_index, t.image_index + 1)
    state_only = load("fake/img-v1", "unlabeled", images=False)
    assert state_only.images is None


def test_gather_is_a_batch_of_the_rows_and_their_frames(fake_datasets):
    generate("fake/img-v1")
    t = load("fake/img-v1", "labeled")
    last = np.r_[np.flatnonzero(np.diff(t.episode_ids)), len(t) - 1]  # each episode's last row
    rows = np.array([0, 3, 3, last[0], last[0] + 1, len(t) - 1])
    b = t.gather(rows, images=True)
    assert set(b) == {"observations", "actions", "next_observations", "terminated", "task_ids",
                      "rewards", "reward_mask", "images", "next_images"}
    for key in ("observations", "actions", "next_observations", "terminated", "task_ids",
                "rewards", "reward_mask"):
        np.testing.assert_array_equal(b[key], getattr(t, key)[rows])
    # within an episode, row t's next frame is row t+1's frame; an episode's last row has its own
    inner = ~np.isin(rows, last)
    np.testing.assert_array_equal(b["next_images"][inner],
                                  t.gather(rows[inner] + 1, images=True)["images"])
    first_of_next = t.gather([last[0] + 1], images=True)["images"][0]
    assert not np.array_equal(b["next_images"][3], first_of_next)
    b["observations"][:] = 0  # a copy: the dataset is untouched
    assert t.observations[rows].any()
    unlabeled = load("fake/img-v1", "unlabeled", images=False)
    assert "rewards" not in unlabeled.gather(rows) and "images" not in unlabeled.gather(rows)
    with pytest.raises(ValueError, match="without images"):
        unlabeled.gather(rows, images=True)


def test_success_examples(fake_datasets):
    generate("fake/success-v1")
    ex = load("fake/success-v1", views.success_examples("door-open"))
    assert len(ex) == 3 and ex.images.shape == (3, 8, 8, 3)
    with pytest.raises(DatasetError, match="success examples"):
        load("fake/success-v1", "unlabeled")
    generate("fake/tiny-v1")
    own = load("fake/tiny-v1", views.success_examples("door-open"))
    lab = load("fake/tiny-v1", views.labeled("door-open"))
    hit = lab.reward_mask & (lab.rewards == 1)
    np.testing.assert_array_equal(own.observations, lab.next_observations[hit])


def test_success_example_seeds_disjoint_from_transitions(fake_datasets):
    from benchmark.data.generation import episode_seed
    from benchmark.data.spec import get_spec

    a, b = get_spec("fake/tiny-v1"), get_spec("fake/success-v1")
    assert all(episode_seed(a, 0, i) % 2 == 0 for i in range(50))
    assert all(episode_seed(b, 0, i, k) % 2 == 1 for i in range(20) for k in range(3))


def test_corrupted_and_truncated_files_are_named(fake_datasets):
    _, cache = fake_datasets
    manifest = generate("fake/tiny-v1")
    shard = cache / "fake/tiny-v1" / manifest.files[0].path
    data = bytearray(shard.read_bytes())
    data[len(data) // 2] ^= 0xFF
    shard.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match="sha256") as err:
        load("fake/tiny-v1")
    assert str(shard) in str(err.value)
    assert not verify("fake/tiny-v1").ok
    shard.write_bytes(bytes(data[: len(data) // 3]))
    report = verify("fake/tiny-v1")
    assert any("truncated" in p and str(shard) in p for p in report.problems)
    with pytest.raises(DatasetError, match=str(shard)):
        reader_mod.read_shard(shard)


def test_unknown_schema_version_refused(fake_datasets, tmp_path, monkeypatch):
    monkeypatch.setattr(fmt, "SCHEMA_VERSION", 99)
    from benchmark.data.episode import Episode

    ep = Episode(0, 1, "x", np.zeros((2, 3), np.float32), np.zeros((1, 4), np.float32),
                 np.zeros(1, bool), np.ones(1, bool), np.zeros((1, 4), np.float32),
                 np.zeros((1, 4), bool))
    path = tmp_path / "future.mcap"
    write_shard(path, [ep], dataset_id="fake/tiny-v1", tasks=("a",) * 4, spec_hash="h", shard="s",
                generator="g")
    with pytest.raises(DatasetError, match="schema version '99' is not supported"):
        reader_mod.read_shard(path)


def test_not_mcap_file_is_refused(tmp_path):
    path = tmp_path / "junk.mcap"
    path.write_bytes(b"not an mcap file at all" * 10)
    with pytest.raises(DatasetError, match="junk.mcap"):
        reader_mod.read_shard(path)


def test_unknown_id_suggests_close_ids(fake_datasets):
    with pytest.raises(DatasetError, match="did you mean 'fake/tiny-v1'"):
        load("fake/tiny-v2")


def test_missing_dataset_says_how_to_get_it(fake_datasets):
    with pytest.raises(DatasetError, match="rewardless datasets get fake/tiny-v1"):
        load("fake/tiny-v1")


def test_unusable_cache_dir(fake_datasets, tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    monkeypatch.setenv("REWARDLESS_DATA", str(blocker / "sub"))
    with pytest.raises(CacheDirError, match="a-file"):
        generate("fake/tiny-v1")


def test_interrupted_generation_resumes_and_never_verifies(fake_datasets):
    _, cache = fake_datasets
    full = generate("fake/tiny-v1")
    folder = cache / "fake/tiny-v1"
    (folder / "manifest.json").unlink()
    (folder / full.files[1].path).unlink()
    (folder / (full.files[2].path + ".partial")).write_bytes(b"half")
    assert not verify("fake/tiny-v1").ok  # no manifest: incomplete
    with pytest.raises(DatasetError):
        load("fake/tiny-v1")
    again = generate("fake/tiny-v1")
    assert [f.sha256 for f in again.files] == [f.sha256 for f in full.files]
    assert verify("fake/tiny-v1").ok


def test_stale_shard_of_edited_spec_is_regenerated(fake_datasets):
    root, cache = fake_datasets
    first = generate("fake/tiny-v1")
    spec_file = root / "fake/tiny-v1" / "spec.toml"
    spec_file.write_text(spec_file.read_text().replace("noise = 0.1", "noise = 0.2"))
    from benchmark.data.spec import get_spec

    get_spec.cache_clear()
    second = generate("fake/tiny-v1")
    assert first.files[0].sha256 != second.files[0].sha256


def _mirrored(root, mirror):
    """fake/tiny-v1 generated into the local mirror `mirror`, its reference manifest pointing
    there: (reference manifest path, its JSON)."""
    generate("fake/tiny-v1", out=mirror)
    publish_reference("fake/tiny-v1", root=mirror)
    ref_path = root / "fake/tiny-v1" / "manifest.json"
    ref = json.loads(ref_path.read_text())
    ref["mirrors"] = [mirror.as_uri() + "/"]
    ref_path.write_text(json.dumps(ref))
    return ref_path, ref


def test_get_prefers_mirror_then_regenerates(fake_datasets, tmp_path):
    root, cache = fake_datasets
    ref_path, ref = _mirrored(root, tmp_path / "mirror")
    logs = []
    get("fake/tiny-v1", log=logs.append)
    assert any("downloaded" in line for line in logs), logs
    assert verify("fake/tiny-v1").ok
    # an unreachable mirror falls back to regeneration with identical bytes
    shutil.rmtree(cache / "fake/tiny-v1")
    ref["mirrors"] = ["http://127.0.0.1:9/nothing/"]
    ref_path.write_text(json.dumps(ref))
    logs.clear()
    manifest = get("fake/tiny-v1", log=logs.append)
    assert any("generating what is missing" in line for line in logs), logs
    assert [f.sha256 for f in manifest.files] == [
        f.sha256 for f in read_manifest(ref_path).files
    ]


def test_one_file_no_mirror_has_costs_only_that_file(fake_datasets, tmp_path, monkeypatch):
    root, cache = fake_datasets
    ref_path, ref = _mirrored(root, tmp_path / "mirror")
    lost = ref["files"][1]["path"]
    (tmp_path / "mirror" / "fake/tiny-v1" / lost).unlink()  # the mirror lacks one file
    made = []
    real = gen._make_shard
    monkeypatch.setattr(gen, "_make_shard", lambda did, plan, folder: made.append(plan.name)
                        or real(did, plan, folder))
    logs = []
    manifest = get("fake/tiny-v1", log=logs.append)
    assert made == [lost]  # the downloaded shards were kept, only the lost one was generated
    assert [f.sha256 for f in manifest.files] == [f["sha256"] for f in ref["files"]]
    assert verify("fake/tiny-v1").ok


def test_regenerated_elsewhere_passes_on_fingerprint(fake_datasets):
    root, cache = fake_datasets
    generate("fake/tiny-v1")
    publish_reference("fake/tiny-v1")
    ref_path = root / "fake/tiny-v1" / "manifest.json"
    ref = json.loads(ref_path.read_text())
    ref["files"][0]["sha256"] = "0" * 64  # as if the reference was made on another machine
    ref_path.write_text(json.dumps(ref))
    report = verify("fake/tiny-v1")
    assert report.ok and any("fingerprint matches" in n for n in report.notes)
    ref["fingerprint"]["per_task"]["door-open"]["success_rate"] += 0.5
    ref_path.write_text(json.dumps(ref))
    assert not verify("fake/tiny-v1").ok


def test_third_party_mcap_decoder_reads_our_files(fake_datasets):
    """Foxglove's own protobuf decoder (mcap-protobuf-support) decodes every topic unaided."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    _, cache = fake_datasets
    manifest = generate("fake/img-v1")
    path = cache / "fake/img-v1" / manifest.files[0].path
    topics = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, msg in reader.iter_decoded_messages():
            topics.setdefault(channel.topic, (schema.name, msg))
    assert set(topics) == {"/episode", "/oracle", "/camera/image"}
    name, image = topics["/camera/image"]
    assert name == "foxglove.CompressedImage" and image.format == "png"
    assert image.data[:4] == b"\x89PNG"
    _, episode = topics["/episode"]
    assert episode.task == "door-open" and episode.length + 1 == episode.observations.shape[0]


def test_concurrent_generation_of_one_dataset_is_refused(fake_datasets):
    from benchmark.data.cache import dataset_dir
    from benchmark.data.generation import exclusive

    folder = dataset_dir("fake/tiny-v1", create=True)
    with exclusive(folder), pytest.raises(DatasetError, match="another generation"):
        generate("fake/tiny-v1")
    generate("fake/tiny-v1")  # the lock is released afterwards


def test_get_waits_for_another_writer_then_uses_its_dataset(fake_datasets):
    """Two processes asking for one dataset (e.g. parallel test workers): the second waits."""
    import threading

    from benchmark.data.cache import dataset_dir
    from benchmark.data.generation import exclusive

    folder = dataset_dir("fake/tiny-v1", create=True)
    holding, release = threading.Event(), threading.Event()

    def writer():  # another lock holder (flock: a second open file conflicts like a process)
        with exclusive(folder):
            holding.set()
            release.wait(10)  # until the reader below is asking
            generate("fake/tiny-v1", locked=True)

    thread = threading.Thread(target=writer, daemon=True)
    thread.start()
    assert holding.wait(30)
    messages: list[str] = []
    threading.Timer(0.5, release.set).start()
    get("fake/tiny-v1", log=messages.append)
    thread.join(10)
    assert not thread.is_alive()
    assert any("waiting for process" in m for m in messages), messages
    assert "made present by another process" in messages[-1], messages
    assert verify("fake/tiny-v1").ok


def test_montage_shows_start_and_success_frames(fake_datasets, tmp_path):
    import cv2

    from benchmark.data.montage import save_montage

    generate("fake/img-v1")
    out = save_montage("fake/img-v1", tmp_path / "m.png")
    image = cv2.imread(str(out))
    # two tasks with episodes -> up to two rows of 2 x (start, success) tiles of 8*3 px + label
    assert image.shape[0] % (18 + 24) == 0 and image.shape[1] == 4 * 24
    with pytest.raises(DatasetError, match="no images"):
        save_montage("fake/tiny-v1", tmp_path / "n.png")


def test_cli_reports_errors_cleanly(fake_datasets):
    from typer.testing import CliRunner

    from benchmark.cli import app

    result = CliRunner().invoke(app, ["datasets", "verify", "fake/tiny-v9"])
    assert result.exit_code == 2 and "did you mean 'fake/tiny-v1'" in result.output
    result = CliRunner().invoke(app, ["datasets", "generate", "fake/tiny-v1"])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(app, ["datasets", "verify", "fake/tiny-v1"])
    assert result.exit_code == 0 and "ok" in result.output
