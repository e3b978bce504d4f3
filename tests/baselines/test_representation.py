"""ACL's pretrained representation: windows, corruption, attention direction, learning, freezing."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from gymnasium import spaces

from baselines.components.representation import (
    ACLConfig,
    ACLModel,
    PretrainedEmbedding,
    Windows,
    pretrain_acl,
)

SMALL = ACLConfig(steps=0, batch_size=32, window=4, embedding_dim=16, embedder_hidden=(32,),
                  model_dim=32, key_dim=8)
OBS = spaces.Box(-np.inf, np.inf, (5,), np.float32)  # 3 state dims + a 2-task one-hot
ACT = spaces.Box(-2.0, 2.0, (2,), np.float32)
INDICATOR = slice(3, 5)


def _walk(episodes=40, length=25, seed=0):
    """Episodes of s' = s + a/2 in 3-d (a predictable sequence), task one-hot in dims 3-4."""
    rng = np.random.default_rng(seed)
    obs, act, ids = [], [], []
    for e in range(episodes):
        s = rng.normal(size=3)
        for _ in range(length):
            a = rng.uniform(-2, 2, 2)
            obs.append(np.r_[s, np.eye(2)[e % 2]])
            act.append(a)
            ids.append(e)
            s = s + np.r_[a, a[0] - a[1]] / 2
    return SimpleNamespace(observations=np.asarray(obs, np.float32),
                           actions=np.asarray(act, np.float32), episode_ids=np.asarray(ids))


def test_windows_stay_in_their_episode_and_repeat_its_first_step():
    w = Windows(np.array([0, 0, 0, 1, 1, 2]), window=3)
    rows, inside = w.rows(np.array([2, 3, 4, 5]))
    np.testing.assert_array_equal(rows, [[0, 1, 2], [3, 3, 3], [3, 3, 4], [5, 5, 5]])
    np.testing.assert_array_equal(inside, [[1, 1, 1], [0, 0, 1], [0, 1, 1], [0, 0, 1]])


def test_interleaved_episodes_are_refused():
    with pytest.raises(ValueError, match="contiguous"):
        Windows(np.array([0, 1, 0]), window=2)


def test_corruption_marginals_missing_vector_and_switch():
    model = ACLModel(3, 2, SMALL, torch.Generator().manual_seed(0))
    with torch.no_grad():
        model.missing_state.fill_(-7.0)
    x = torch.arange(4000 * 4 * 3, dtype=torch.float32).reshape(4000, 4, 3)
    out, predicted = model.corrupt(x, model.missing_state, torch.Generator().manual_seed(1))
    dropped = (out == -7.0).all(-1)
    switched = (out == x.roll(-1, 0)).all(-1)
    assert abs(dropped.float().mean() - 0.3) < 0.01
    assert abs(switched.float().mean() - 0.15) < 0.01
    assert abs(predicted.float().mean() - 0.6) < 0.01
    assert not (dropped & switched).any() and predicted[dropped | switched].all()
    untouched = ~(dropped | switched)
    torch.testing.assert_close(out[untouched], x[untouched])


def test_each_step_attends_to_itself_and_later_steps_only():
    model = ACLModel(3, 2, SMALL, torch.Generator().manual_seed(0)).eval()
    s, a = torch.randn(2, 4, 3), torch.randn(2, 4, 2)
    base = model.predict(s, a)
    first = s.clone()
    first[:, 0] += 5.0  # step 0 changes: steps 1-3 do not look back at it
    out = model.predict(first, a)
    torch.testing.assert_close(out[:, 1:], base[:, 1:])
    assert not torch.allclose(out[:, 0], base[:, 0])
    last = s.clone()
    last[:, 3] += 5.0  # the last step changes: every step looks ahead at it
    out = model.predict(last, a)
    assert all(not torch.allclose(out[:, t], base[:, t]) for t in range(4))


def test_pretraining_learns_the_sequence_and_is_seeded():
    data = _walk()
    config = dataclasses.replace(SMALL, steps=300, lr=3e-3)
    first, info = pretrain_acl(data, OBS, ACT, config, "standardize", INDICATOR, seed=0)
    # 0.6 x 32 x 4 ~ 77 predicted states a batch: an untrained model's loss is ~log 77 = 4.3
    # and its accuracy ~1/77 (it reached 3.7 and 0.15; with the true states only kept, 0.87)
    assert info["acl/loss_final"] < 3.9 and info["acl/accuracy"] > 0.07, info
    again, _ = pretrain_acl(data, OBS, ACT, config, "standardize", INDICATOR, seed=0)
    other, _ = pretrain_acl(data, OBS, ACT, config, "standardize", INDICATOR, seed=1)
    obs = torch.from_numpy(data.observations[:50])
    torch.testing.assert_close(first(obs), again(obs), rtol=0, atol=0)
    assert not torch.allclose(first(obs), other(obs))


def test_embedding_is_frozen_and_passes_the_task_indicator_beside_it():
    data = _walk(episodes=4)
    emb, _ = pretrain_acl(data, OBS, ACT, dataclasses.replace(SMALL, steps=5), "standardize",
                          INDICATOR, seed=0)
    assert isinstance(emb, PretrainedEmbedding) and emb.out_dim == 16 + 2
    assert not any(p.requires_grad for p in emb.parameters())
    obs = torch.from_numpy(data.observations[:6])
    out = emb(obs)
    torch.testing.assert_close(out[:, 16:], obs[:, 3:])
    swapped = obs.clone()
    swapped[:, 3:] = swapped[:, 3:].flip(1)  # another task: only the indicator columns move
    torch.testing.assert_close(emb(swapped)[:, :16], out[:, :16])
    torch.testing.assert_close(emb(swapped)[:, 16:], swapped[:, 3:])


def test_global_rng_does_not_change_the_embedding():
    data, config = _walk(episodes=4), dataclasses.replace(SMALL, steps=3)
    obs = torch.from_numpy(data.observations[:20])
    out = []
    for global_seed in (5, 6):
        torch.manual_seed(global_seed)
        emb, _ = pretrain_acl(data, OBS, ACT, config, "identity", INDICATOR, seed=0)
        out.append(emb(obs))
    torch.testing.assert_close(out[0], out[1], rtol=0, atol=0)


def test_images_and_bad_settings_are_refused_with_a_reason():
    images = spaces.Dict({"image": spaces.Box(0, 255, (8, 8, 3), np.uint8),
                          "state": spaces.Box(-1, 1, (3,), np.float32)})
    with pytest.raises(ValueError, match="state observations"):
        pretrain_acl(_walk(episodes=2), images, ACT, SMALL, "identity", None, seed=0)
    with pytest.raises(ValueError, match="probabilities"):
        ACLConfig(drop_prob=0.9, switch_prob=0.2)
    with pytest.raises(ValueError, match="batch_size"):
        ACLConfig(batch_size=1)


def test_pretraining_leaves_the_global_rng_as_it_found_it():
    torch.manual_seed(7)
    before = torch.get_rng_state()
    pretrain_acl(_walk(episodes=4), OBS, ACT, dataclasses.replace(SMALL, steps=3), "identity",
                 INDICATOR, seed=0)
    assert torch.equal(before, torch.get_rng_state())
