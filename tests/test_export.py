"""Exports for other libraries: read back by numpy and by Minari itself, equal to load()'s view."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from benchmark import data, envs
from benchmark.export import export, minari_id

DOORDRAWER_TINY = "doordrawer/multitask-tiny-v1"


@pytest.fixture(scope="module")
def doordrawer_tiny():
    data.get(DOORDRAWER_TINY, log=lambda _: None)  # present, or regenerated (~5 s)
    return DOORDRAWER_TINY


@pytest.fixture
def minari_root(tmp_path, monkeypatch):
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return root


def _episodes_of(t: data.Transitions):
    """(rows, observations T+1) of every episode of a loaded view, in order."""
    bounds = np.flatnonzero(np.diff(t.episode_ids)) + 1
    for rows in np.split(np.arange(len(t)), bounds):
        yield rows, np.concatenate([t.observations[rows], t.next_observations[rows[-1:]]])


@pytest.mark.parametrize("dataset_id, view", [
    ("toy/reach-v1", "labeled"),
    ("toy/reach-v1", "unlabeled"),
    (DOORDRAWER_TINY, "oracle"),
])
def test_minari_reads_back_the_view_episode_by_episode(dataset_id, view, minari_root, request):
    minari = pytest.importorskip("minari")
    if dataset_id == DOORDRAWER_TINY:
        request.getfixturevalue("doordrawer_tiny")
    with warnings.catch_warnings():
        # Minari warns for each metadata field left out ("`author` is set to None"): none is.
        warnings.filterwarnings("error", message=".*is set to None")
        done = export(dataset_id, "minari", view=view)
    assert done.path == minari_root / minari_id(dataset_id, view)
    ours = data.load(dataset_id, view=view)
    theirs = minari.load_dataset(done.name)
    assert theirs.total_steps == len(ours) == done.transitions
    assert theirs.total_episodes == int(ours.episode_ids.max()) + 1 == done.episodes
    own = (ours.rewards[np.arange(len(ours)), ours.task_ids] if view == "oracle"
           else ours.rewards if ours.rewards is not None else np.full(len(ours), np.nan))
    metadata = list(theirs.storage.get_episode_metadata(range(theirs.total_episodes)))
    for (rows, observations), ep, meta in zip(_episodes_of(ours), theirs.iterate_episodes(),
                                              metadata, strict=True):
        np.testing.assert_array_equal(ep.observations, observations)
        np.testing.assert_array_equal(ep.actions, ours.actions[rows])
        np.testing.assert_array_equal(ep.rewards, own[rows])  # NaN == NaN here
        np.testing.assert_array_equal(ep.terminations, ours.terminated[rows])
        np.testing.assert_array_equal(ep.truncations, ours.truncated[rows])
        assert meta["options"]["task"] == ours.tasks[ours.task_ids[rows[0]]]
        if view == "oracle":
            np.testing.assert_array_equal(ep.infos["task_rewards"][1:], ours.rewards[rows])
    assert ours.truncated.any()  # the comparison above saw both endings kept apart
    env = theirs.recover_environment(eval_env=True)  # the evaluation env, guard included
    assert type(env).__name__ == "StabilityGuard"
    assert env.unwrapped.spec.id == envs.get(data.get_spec(dataset_id).domain).env_id
    env.close()
    side = json.loads(done.sidecar.read_text())
    assert side["dataset_id"] == dataset_id and side["view"] == view
    assert side["sha256"] == data.get(dataset_id).content_id


def test_npz_round_trip_is_the_view_with_a_sidecar(tmp_path):
    done = export("toy/reach-v1", "npz", view="labeled:left", out=tmp_path)
    assert done.path == tmp_path / "toy-reach-labeled-left-v1.npz"
    assert sorted(p.name for p in tmp_path.iterdir()) == [  # no temp file left behind
        "toy-reach-labeled-left-v1.json", "toy-reach-labeled-left-v1.npz"]
    ours = data.load("toy/reach-v1", view="labeled:left")
    with np.load(done.path) as z:  # no pickles: allow_pickle stays False
        got = dict(z)
    for key, mine in [("observations", ours.observations), ("actions", ours.actions),
                      ("next_observations", ours.next_observations), ("rewards", ours.rewards),
                      ("terminals", ours.terminated), ("timeouts", ours.truncated),
                      ("task_ids", ours.task_ids), ("episode_ids", ours.episode_ids),
                      ("reward_mask", ours.reward_mask)]:
        np.testing.assert_array_equal(got[key], mine, err_msg=key)
        assert got[key].dtype == mine.dtype, key
    assert list(got["tasks"]) == list(ours.tasks)
    assert np.isnan(got["rewards"][~got["reward_mask"]]).all() and got["reward_mask"].any()
    side = json.loads(done.sidecar.read_text())
    manifest = data.get("toy/reach-v1")
    assert {k: side[k] for k in ("dataset_id", "sha256", "view", "file")} == {
        "dataset_id": "toy/reach-v1", "sha256": manifest.content_id, "view": "labeled:left",
        "file": done.path.name}
    from benchmark import __version__
    from benchmark.data.download import sha256_file

    assert side["rewardless_version"] == __version__
    assert side["file_sha256"] == sha256_file(done.path)
    assert side["keys"]["observations"]["shape"] == list(ours.observations.shape)


def _cli(*argv, env=None):
    out = subprocess.run([sys.executable, "-m", "benchmark.cli", "datasets", "export", *argv],
                         capture_output=True, text=True, timeout=120,
                         env={**os.environ, **(env or {})})
    return out.returncode, " ".join((out.stdout + out.stderr).split())


def test_the_cli_exports_and_says_where(tmp_path):
    code, text = _cli("toy/reach-v1", "--format", "npz", "--view", "oracle", "--out",
                      str(tmp_path))
    assert code == 0, text
    assert f"-> {tmp_path / 'toy-reach-oracle-v1.npz'}" in text
    code, text = _cli("toy/reach-v1", "--format", "npz", "--view", "oracle", "--out",
                      str(tmp_path))
    assert code == 2 and "exists; pass --force" in text  # never replaced silently


@pytest.mark.parametrize("argv, says", [
    (["toy/nope-v1", "--format", "npz"], "unknown dataset id 'toy/nope-v1'"),
    (["toy/reach-v1", "--format", "parquet"], "unknown export format 'parquet'"),
    (["toy/reach-v1", "--format", "npz", "--view", "labeled:up"], "unknown task 'up'"),
    (["toy/reach-v1", "--format", "npz", "--view", "rewards"], "unknown view 'rewards'"),
    (["toy/reach-v1", "--format", "npz", "--images"], "toy/reach-v1 has no images"),
])
def test_bad_input_is_a_plain_error_and_status_2(argv, says, tmp_path):
    code, text = _cli(*argv, "--out", str(tmp_path / "out"))
    assert code == 2, text
    assert says in text and "Traceback" not in text
    assert not (tmp_path / "out").exists()  # refused before anything was created


def test_an_out_dir_that_cannot_be_made_is_named_and_nothing_is_written(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for fmt in ("npz", "minari"):
        code, text = _cli("toy/reach-v1", "--format", fmt, "--out", str(blocker / "sub"))
        assert code == 2 and f"cannot create the output folder {blocker / 'sub'}" in text, text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_a_read_only_out_dir_is_named(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere (root)")
        code, text = _cli("toy/reach-v1", "--format", "npz", "--out", str(locked))
        assert code == 2 and f"the output folder {locked} is not writable" in text, text
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o700)


def test_a_failed_npz_write_leaves_nothing(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", broken)
    from benchmark.errors import ExportError

    with pytest.raises(ExportError, match="cannot write .*toy-reach-labeled-v1.npz"):
        export("toy/reach-v1", "npz", out=tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_minari_image_export_holds_the_envs_dict_observations(minari_root):
    """Frames and states per observation, as the env with images observes them."""
    minari = pytest.importorskip("minari")
    dataset_id = "multimodal/replay-tiny-v1"
    data.get(dataset_id, log=lambda _: None)  # present, or regenerated with its frames
    done = export(dataset_id, "minari", view="unlabeled", images=True)
    assert done.path == minari_root / minari_id(dataset_id, "unlabeled", images=True)
    assert done.name.endswith("-unlabeled-images-v1")
    ours = data.load(dataset_id, view="unlabeled", images=True)
    theirs = minari.load_dataset(done.name)
    assert theirs.total_steps == len(ours)
    env = theirs.recover_environment()
    assert set(env.observation_space.spaces) == {"image", "state"}
    env.close()
    for (rows, states), ep in zip(_episodes_of(ours), theirs.iterate_episodes(), strict=True):
        frames = np.concatenate([ours.image_index[rows], ours.next_image_index[rows[-1:]]])
        np.testing.assert_array_equal(ep.observations["image"], ours.images[frames])
        np.testing.assert_array_equal(ep.observations["state"], states)
        assert ep.observations["image"].dtype == np.uint8
