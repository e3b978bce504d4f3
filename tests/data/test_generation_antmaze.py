"""The tiny AntMaze datasets: same bytes, the committed references, and the data's invariants."""

import numpy as np
import pytest

from benchmark.data import generate, load, verify, views
from benchmark.data.catalog import reference_manifest
from benchmark.data.manifest import compare_fingerprints, read_manifest
from benchmark.envs.antmaze.env import GOAL_RADIUS
from benchmark.envs.antmaze.maze import MAZES

TINY = ("antmaze/medium-tiny-v1", "antmaze/large-tiny-v1")


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    for did in TINY:
        generate(did, out=root, workers=1)
    return root


def test_same_seed_same_bytes_in_parallel(root, tmp_path):
    again = generate(TINY[0], out=tmp_path, workers=2)
    first = read_manifest(root / TINY[0] / "manifest.json")
    assert [f.sha256 for f in again.files] == [f.sha256 for f in first.files]


@pytest.mark.parametrize("dataset_id", TINY)
def test_matches_committed_reference(root, dataset_id):
    reference = reference_manifest(dataset_id)
    assert reference is not None, f"datasets/{dataset_id}/manifest.json missing"
    ours = read_manifest(root / dataset_id / "manifest.json")
    assert compare_fingerprints(ours.fingerprint, reference.fingerprint) == []
    assert verify(dataset_id, root=root).ok


@pytest.mark.parametrize("dataset_id", TINY)
def test_labels_endings_and_shares(root, dataset_id):
    maze = MAZES[dataset_id.split("/")[1].split("-")[0]]
    data = load(dataset_id, views.oracle(), root=root)
    k = len(maze.tasks)
    assert data.rewards.shape == (len(data), k)
    # Every task's label is its goal radius around the torso after the step: recomputed here.
    goals = np.stack([maze.goal_xy(t) for t in maze.tasks])
    dist = np.linalg.norm(data.next_observations[:, None, :2] - goals[None], axis=-1)
    np.testing.assert_array_equal(data.rewards, (dist <= GOAL_RADIUS).astype(np.float32))
    # The task one-hot follows the 29 ant numbers and says the task of origin.
    np.testing.assert_array_equal(data.observations[:, 29:].argmax(1), data.task_ids)
    # Endings: terminated exactly where the own task's reward is 1, which ends the episode;
    # otherwise truncated at 1000 steps; never both.
    own = data.rewards[np.arange(len(data)), data.task_ids]
    np.testing.assert_array_equal(data.terminated, own == 1.0)
    assert not (data.terminated & data.truncated).any()
    last = np.r_[data.episode_ids[1:] != data.episode_ids[:-1], True]
    np.testing.assert_array_equal(last, data.terminated | data.truncated)
    lengths = np.bincount(data.episode_ids)
    ended_by_time = np.flatnonzero(data.truncated)
    assert (lengths[data.episode_ids[ended_by_time]] == 1000).all()
    # One contiguous share per task, equal in episodes; other tasks' rewards are in the data.
    assert (np.diff(data.task_ids) >= 0).all()
    episodes = [len(np.unique(data.episode_ids[data.task_ids == t])) for t in range(k)]
    assert len(set(episodes)) == 1
    for t in range(k):
        assert data.rewards[data.task_ids != t, t].sum() > 0, maze.tasks[t]
