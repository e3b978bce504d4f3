"""Reward sources, sharing rules, the task-balanced sampler and condition_on_task."""

import dataclasses
import functools

import numpy as np
import pytest
import torch

from baselines.components import rewards, sharing
from baselines.learners.multitask import TaskBalancedSampler
from baselines.learners.rce import future_rows
from benchmark import envs
from benchmark import tasks as T
from benchmark.data import Transitions

RELABEL = functools.partial(T.condition_on_task, "toy3")


@pytest.fixture(autouse=True)
def three_task_domain(monkeypatch):
    """A (x, y, one-hot of 3) layout, like the toy's with one more task (a record, no env)."""
    monkeypatch.setitem(envs._DOMAINS, "toy3", envs.Domain(
        name="toy3", tasks=("t0", "t1", "t2"), env_id="Test/Toy3-v0", env_entry_point="none:none",
        episode_steps=5, task_indicator=T.TaskIndicator(offset=2, num_tasks=3), roller="none:none",
        images=False))


def _data(k=3, sizes=(50, 7, 30), seed=0, oracle=False):
    """An in-memory multi-task Transitions fixture in the toy3 layout."""
    rng = np.random.default_rng(seed)
    ids = np.repeat(np.arange(k), sizes)
    n = len(ids)
    obs = np.concatenate([rng.normal(size=(n, 2)), np.eye(k)[ids]], 1).astype(np.float32)
    nxt = np.concatenate([rng.normal(size=(n, 2)), np.eye(k)[ids]], 1).astype(np.float32)
    true = (rng.random((n, k)) < 0.3).astype(np.float32)
    own = true[np.arange(n), ids]
    return Transitions(
        dataset_id="test/toy3-v0", view="oracle" if oracle else "labeled",
        tasks=tuple(f"t{i}" for i in range(k)), observations=obs,
        actions=rng.uniform(-1, 1, (n, 2)).astype(np.float32), next_observations=nxt,
        terminated=np.zeros(n, bool), truncated=np.zeros(n, bool), task_ids=ids.astype(np.int64),
        episode_ids=np.arange(n) // 5, rewards=true if oracle else own,
        reward_mask=np.ones(n, bool))


# ------------------------------------------------------------------------- condition_on_task


def test_condition_on_task_replaces_only_the_indicator():
    obs = np.arange(2 * 43, dtype=np.float32).reshape(2, 43)
    out = T.condition_on_task("doordrawer", obs, np.array([2, 0]))
    np.testing.assert_array_equal(out[:, :39], obs[:, :39])
    np.testing.assert_array_equal(out[:, 39:], np.eye(4, dtype=np.float32)[[2, 0]])
    np.testing.assert_array_equal(T.task_of("doordrawer", out), [2, 0])
    assert out.dtype == obs.dtype and obs[0, 39] == 39  # input untouched
    single = T.condition_on_task("doordrawer", obs[0], 3)
    np.testing.assert_array_equal(single[39:], [0, 0, 0, 1])


def test_condition_on_task_rejects_bad_input():
    with pytest.raises(ValueError, match="task ids"):
        T.condition_on_task("doordrawer", np.zeros((1, 43), np.float32), 4)
    with pytest.raises(ValueError, match="dims"):
        T.condition_on_task("doordrawer", np.zeros((1, 10), np.float32), 0)
    with pytest.raises(KeyError, match="no task indicator"):
        T.condition_on_task("multimodal", np.zeros((1, 43), np.float32), 0)


def test_indicator_matches_the_doordrawer_env():
    import gymnasium as gym

    import benchmark.envs  # noqa: F401

    assert T.domain_of("doordrawer") == "doordrawer" and T.domain_of("toy") == "toy"
    env = gym.make("Rewardless/DoorDrawer-v1")
    try:
        for i, task in enumerate(benchmark.envs.get("doordrawer").tasks):
            obs, _ = env.reset(seed=0, options={"task": task})
            np.testing.assert_array_equal(T.condition_on_task("doordrawer", obs, i), obs)
            assert T.task_of("doordrawer", obs) == i
    finally:
        env.close()


def test_indicator_matches_the_toy_env():
    from benchmark.envs.toy.env import ToyReachEnv

    obs, _ = ToyReachEnv("right").reset(seed=0)
    np.testing.assert_array_equal(T.condition_on_task("toy", obs, 1), obs)


# ------------------------------------------------------------------------- sampler


def test_sampler_blocks_are_balanced_relabeled_and_own_first():
    data = _data()
    s = TaskBalancedSampler(data, range(3), 60, 0.5, RELABEL)
    b = s.sample(np.random.default_rng(0))
    assert len(b["rows"]) == 60
    np.testing.assert_array_equal(b["target"], np.repeat([0, 1, 2], 20))
    own = b["own"].reshape(3, 20)
    assert own[:, :10].all() and not own[:, 10:].any()
    np.testing.assert_array_equal(T.task_of("toy3", b["observations"]), b["target"])
    np.testing.assert_array_equal(T.task_of("toy3", b["next_observations"]), b["target"])
    np.testing.assert_array_equal(b["observations"][:, :2], data.observations[b["rows"], :2])
    # own rows come from the target task, shared rows from the others (over many draws)
    rows = np.stack([s.rows(np.random.default_rng(i)) for i in range(200)]).reshape(200, 3, 20)
    src = data.task_ids[rows]
    assert (src[:, :, :10] == np.arange(3)[None, :, None]).all()
    assert (src[:, :, 10:] != np.arange(3)[None, :, None]).all()
    # shared rows are uniform over the other tasks' rows: the 7-row task 1 is rare in block 0
    frac = (src[:, 0, 10:] == 1).mean()
    assert abs(frac - 7 / 37) < 0.03
    assert set(np.unique(rows[:, 1, 10:])) == set(np.flatnonzero(data.task_ids != 1))


def test_a_shared_row_does_not_carry_its_source_tasks_termination():
    """AntMaze: a row that ended task j's episode (its goal) ends nothing as task i's row."""
    data = dataclasses.replace(_data(), terminated=np.ones(87, bool))
    for fraction in (0.5, None):  # task-blocked sharing, and the pooled rule
        b = TaskBalancedSampler(data, range(3), 60, fraction, RELABEL).sample(
            np.random.default_rng(2))
        assert b["own"].any() and not b["own"].all()
        np.testing.assert_array_equal(b["terminated"], b["own"].astype(np.float32))


def test_no_sharing_sampler_has_only_own_rows():
    s = TaskBalancedSampler(_data(), range(3), 30, 0.0, RELABEL)
    assert s.sample(np.random.default_rng(1))["own"].all()


# ------------------------------------------------------------------------- reward sources


def _batch(data, fraction=0.5, seed=0):
    sampler = TaskBalancedSampler(data, range(3), 60, fraction, RELABEL)
    return sampler.sample(np.random.default_rng(seed))


def test_zero_shared_rewards_shared_rows_zero_and_keeps_own_labels():
    data = _data()
    src = rewards.ZeroShared()
    src.setup(data, RELABEL, 0)
    for seed in range(20):
        b = _batch(data, seed=seed)
        r = src.rewards(b)
        assert (r[~b["own"]] == 0.0).all()
        np.testing.assert_array_equal(r[b["own"]], data.rewards[b["rows"][b["own"]]])


def test_own_rewards_refuse_shared_rows():
    data = _data()
    src = rewards.OwnRewards()
    src.setup(data, RELABEL, 0)
    b = _batch(data, 0.0)
    np.testing.assert_array_equal(src.rewards(b), data.rewards[b["rows"]])
    with pytest.raises(ValueError, match="shared"):
        src.rewards(_batch(data, 0.5))


def test_true_rewards_use_the_target_tasks_column():
    data = _data(oracle=True)
    src = rewards.TrueRewards()
    src.setup(data, RELABEL, 0)
    b = _batch(data)
    np.testing.assert_array_equal(src.rewards(b), data.rewards[b["rows"], b["target"]])
    with pytest.raises(ValueError, match="oracle"):
        src.setup(_data(), RELABEL, 0)
    assert src.view == "oracle" and rewards.ZeroShared.view == "labeled"


@pytest.mark.parametrize("kind", ["supervised", "success"])
def test_learned_classifier_learns_a_separable_reward(kind):
    torch.manual_seed(0)
    data = _data(sizes=(200, 200, 200))
    # reward of task t := next x > 0 for t even, next x < 0 for t odd (own labels only)
    x = data.next_observations[:, 0]
    data = dataclasses.replace(
        data, rewards=np.where(data.task_ids % 2 == 0, x > 0, x < 0).astype(np.float32))
    fast = rewards.ClassifierConfig(steps=200, lr=3e-3, batch_size=96, hidden_dims=(64, 64))
    src = rewards.LearnedClassifier(kind, relabel_own=kind == "success", config=fast)
    src.setup(data, RELABEL, 0)
    assert np.isfinite(src.losses).all() and src.losses[-1] < src.losses[0]
    b = _batch(data)
    r = src.rewards(b)
    assert ((0 <= r) & (r <= 1)).all()
    nx = b["next_observations"][:, 0]
    truth = np.where(b["target"] % 2 == 0, nx > 0, nx < 0)
    assert ((r > 0.5) == truth)[np.abs(nx) > 0.3].mean() > 0.85
    if kind == "supervised":  # Reward Predictor keeps own labels
        np.testing.assert_array_equal(r[b["own"]], data.rewards[b["rows"][b["own"]]])
    state = src.state_dict()
    other = rewards.LearnedClassifier(kind, relabel_own=kind == "success",
                                      config=rewards.ClassifierConfig(steps=1, batch_size=96,
                                                                     hidden_dims=(64, 64)))
    other.setup(data, RELABEL, 1)
    other.load_state_dict(state)
    np.testing.assert_array_equal(other.rewards(b), r)


# ------------------------------------------------------------------------- sharing rules


def test_percentile_threshold_and_weight_on_known_values():
    q = torch.tensor([[1.0, 2.0, 3.0, 4.0, 5.0], [10.0, 0.0, 20.0, 30.0, 40.0]])
    np.testing.assert_allclose(sharing.percentile_threshold(q, 50).squeeze(1), [3.0, 20.0])
    np.testing.assert_allclose(sharing.percentile_threshold(q, 25).squeeze(1), [2.0, 10.0])
    np.testing.assert_allclose(sharing.percentile_threshold(q, 90).squeeze(1), [4.6, 36.0])
    w = sharing.sharing_weight(torch.tensor([0.0, 2.0, -2.0]), 2.0)
    np.testing.assert_allclose(w, [0.5, 1 / (1 + np.exp(-1)), 1 / (1 + np.exp(1))], rtol=1e-6)


def test_running_scale_is_an_ema_of_mean_abs_delta():
    s = sharing.RunningScale(momentum=0.9)
    assert s.update(torch.tensor([1.0, -3.0])) == pytest.approx(2.0)  # first batch seeds it
    assert s.update(torch.tensor([-4.0, 4.0])) == pytest.approx(0.9 * 2.0 + 0.1 * 4.0)
    assert sharing.RunningScale().update(torch.zeros(3)) == pytest.approx(1e-6)  # floor


def test_conservative_weight_on_a_known_batch():
    rule = sharing.ConservativeWeight(percentile=50, tau_momentum=0.5, shared_fraction=0.5)
    # two tasks, blocks of 4, two own rows then two shared rows each
    own = torch.tensor([True, True, False, False, True, True, False, False])
    q = torch.tensor([1.0, 3.0, 4.0, 0.0, 10.0, 20.0, 15.0, 17.0])
    w = rule.weights(lambda: q, own, 2)
    # medians: 2 and 15; Delta shared = [2, -2] and [0, 2]; tau = mean|Delta| = 1.5
    delta = torch.tensor([2.0, -2.0, 0.0, 2.0])
    expect = torch.sigmoid(delta / 1.5)
    np.testing.assert_allclose(w, [1, 1, *expect[:2], 1, 1, *expect[2:]], rtol=1e-6)
    assert rule.last["sharing/tau"] == pytest.approx(1.5)
    assert ((w >= 0) & (w <= 1)).all()
    w2 = rule.weights(lambda: q, own, 2)  # tau = 0.5 * 1.5 + 0.5 * 1.5
    np.testing.assert_allclose(w2, w, rtol=1e-6)
    assert rule.state_dict() == {"tau": pytest.approx(1.5)}
    with pytest.raises(ValueError, match="task-blocked"):
        rule.weights(lambda: q, own.flip(0), 2)


def test_unweighted_rules():
    assert sharing.NoSharing().shared_fraction == 0.0
    assert sharing.ShareAll().shared_fraction == 0.5
    assert sharing.ShareAll().weights(None, torch.ones(4, dtype=bool), 2) is None
    with pytest.raises(ValueError):
        sharing.ShareAll(0.0)


def test_future_rows_stay_in_the_episode():
    ep = np.array([0, 0, 0, 0, 1, 1, 2, 2, 2, 2, 2])
    np.testing.assert_array_equal(future_rows(ep, 3), [2, 3, 3, 3, 5, 5, 8, 9, 10, 10, 10])
    np.testing.assert_array_equal(future_rows(ep, 1), np.arange(11))


def test_single_task_sampler_without_indicator_takes_the_rows_as_they_are():
    data = _data()
    s = TaskBalancedSampler(data, [1], 16, 0.0, None)
    b = s.sample(np.random.default_rng(0))
    assert (b["target"] == 1).all() and b["own"].all()
    assert (data.task_ids[b["rows"]] == 1).all()
    gathered = data.gather(b["rows"])
    for key in ("observations", "next_observations", "actions"):
        np.testing.assert_array_equal(b[key], gathered[key])  # nothing relabeled
    shared = TaskBalancedSampler(data, [1], 16, 0.5, None).sample(np.random.default_rng(1))
    assert shared["own"][:8].all() and not shared["own"][8:].any()
    np.testing.assert_array_equal(shared["observations"], data.observations[shared["rows"]])


def test_sampler_batches_are_the_datasets_own_gather():
    data = _data()
    b = TaskBalancedSampler(data, range(3), 30, 0.5, RELABEL).sample(np.random.default_rng(2))
    g = data.gather(b["rows"])
    np.testing.assert_array_equal(b["actions"], g["actions"])
    np.testing.assert_array_equal(b["task_ids"], g["task_ids"])
    np.testing.assert_array_equal(b["terminated"], g["terminated"].astype(np.float32))
    np.testing.assert_array_equal(b["observations"], RELABEL(g["observations"], b["target"]))
    assert "rewards" not in b  # the training reward is the reward source's, not the view's
