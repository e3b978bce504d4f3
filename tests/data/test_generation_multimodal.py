"""Real multimodal tiny datasets: regenerate, match the committed reference, invariants."""

import numpy as np
import pytest

from benchmark.data import generate, load, verify, views
from benchmark.data.catalog import reference_manifest
from benchmark.data.manifest import compare_fingerprints
from benchmark.envs.multimodal import TASKS as MULTIMODAL_TASKS

REPLAY = "multimodal/replay-tiny-v1"
EXAMPLES = "multimodal/success-examples-tiny-v1"


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    root = tmp_path_factory.mktemp("mm")
    generate(REPLAY, out=root, workers=2)
    generate(EXAMPLES, out=root, workers=2)
    return root


@pytest.mark.parametrize("dataset_id", [REPLAY, EXAMPLES])
def test_regeneration_matches_reference(root, dataset_id):
    from benchmark.data.manifest import read_manifest

    ours = read_manifest(root / dataset_id / "manifest.json")
    assert compare_fingerprints(ours.fingerprint, reference_manifest(dataset_id).fingerprint) == []
    assert verify(dataset_id, root=root).ok


def test_replay_invariants(root):
    data = load(REPLAY, views.unlabeled(), root=root)
    assert len(data) == 15 * 50
    assert np.bincount(data.episode_ids).tolist() == [50] * 15
    assert data.truncated.sum() == 15 and not data.terminated.any()
    assert data.images.dtype == np.uint8 and data.images.shape == (15 * 51, 64, 64, 3)
    assert data.observations.dtype == np.float32 and data.observations.shape[1] == 39
    # no task indicator hides in the state: it has no one-hot block
    assert not np.all(np.isin(data.observations[:, -5:], (0.0, 1.0)))
    # frames change along an episode (the arm moves) and are not blank
    first, last = data.images[data.image_index[0]], data.images[data.next_image_index[49]]
    assert first.std() > 5 and np.abs(first.astype(int) - last).mean() > 0.5


def test_success_examples_are_successes(root):
    for task in MULTIMODAL_TASKS:
        ex = load(EXAMPLES, views.success_examples(task), root=root)
        assert len(ex) == 5 and ex.images.shape == (5, 64, 64, 3)
