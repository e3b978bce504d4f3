"""The npz export of an image dataset (the fake one of conftest: no MuJoCo, no rendering)."""

import numpy as np

from benchmark import data
from benchmark.export import export


def test_npz_with_images_keeps_frames_as_uint8(fake_datasets, tmp_path):
    data.get("fake/img-v1")
    done = export("fake/img-v1", "npz", view="oracle", out=tmp_path / "out", images=True)
    ours = data.load("fake/img-v1", view="oracle", images=True)
    with np.load(done.path) as z:
        assert z["images"].dtype == np.uint8
        np.testing.assert_array_equal(z["images"], ours.images)
        np.testing.assert_array_equal(z["images"][z["next_image_index"]],
                                      ours.images[ours.next_image_index])
        np.testing.assert_array_equal(z["task_rewards"], ours.rewards)
        assert "reward_mask" not in z  # every row labeled
