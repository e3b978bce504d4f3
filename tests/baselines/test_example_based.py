"""The example-based methods of Table 1 (CEBORL, RCE, ORIL, d-CQL) on the multimodal suite.

State level, on the tiny fixtures multimodal/replay-tiny-v1 and success-examples-tiny-v1 (the
smoke profile's data, one task per agent, no task indicator).
"""

import dataclasses
import io
from functools import cache

import numpy as np
import pytest
import torch

from baselines.ceborl import CEBORL
from baselines.components.rewards import ClassifierConfig, GoalDistance, LearnedClassifier
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.cql import tanh_gaussian_sample
from baselines.learners.multitask import TaskBalancedSampler, example_observations
from baselines.learners.rce import RCE
from baselines.learners.rce import Config as RCEConfig
from benchmark import protocol
from benchmark.agent import AgentSpec, load_method, run_config
from benchmark.data import get
from benchmark.evaluate import make_env
from benchmark.runner.loop import load_data

EXAMPLE_BASED = ("ceborl", "rce-examples", "oril", "d-cql")
TASK = "door-open"


@cache
def _loaded(name: str):
    p = protocol.get("multimodal", "smoke")
    for dataset_id in (p.dataset_id, p.success_examples_id):
        get(dataset_id)  # present in a fresh cache too (downloaded or regenerated)
    m = load_method(name)
    data, examples, _ = load_data(m, p, TASK)
    return p, data, examples


def _spec(name: str, seed: int = 0) -> AgentSpec:
    p, data, examples = _loaded(name)
    env = make_env(p, TASK)
    return AgentSpec("multimodal", p.tasks, TASK, env.observation_space, env.action_space, data,
                     examples, seed)


@pytest.mark.parametrize("name", EXAMPLE_BASED)
def test_trains_a_few_hundred_updates_at_smoke_and_resumes(name):
    m = load_method(name)
    assert m.data.view == "unlabeled" and m.data.success_examples
    config = run_config(m, "multimodal", "smoke")
    spec = _spec(name)
    assert spec.data.rewards is None
    torch.manual_seed(0)
    agent = m(config, spec)
    rng = np.random.default_rng(0)
    for _ in range(200):
        info = agent.update(agent.sample(rng))
        assert all(np.isfinite(v) for v in info.values()), info
    obs = np.zeros(spec.observation_space.shape, np.float32)
    assert spec.action_space.contains(agent.act(obs, TASK))
    buf = io.BytesIO()
    torch.save(agent.state_dict(), buf)
    buf.seek(0)
    other = m(config, dataclasses.replace(spec, seed=9))
    other.load_state_dict(torch.load(buf, weights_only=False))
    rng_b = np.random.default_rng()
    rng_b.bit_generator.state = rng.bit_generator.state
    assert ([agent.update(agent.sample(rng)) for _ in range(2)]
            == [other.update(other.sample(rng_b)) for _ in range(2)])


def test_pooled_replay_ignores_the_task_of_origin():
    _, data, _ = _loaded("ceborl")
    shuffled = dataclasses.replace(data, task_ids=np.random.default_rng(0).permutation(
        data.task_ids))
    a, b = (TaskBalancedSampler(d, [1], 64, None, None) for d in (data, shuffled))
    rows_a = np.concatenate([a.sample(np.random.default_rng(s))["rows"] for s in range(20)])
    rows_b = np.concatenate([b.sample(np.random.default_rng(s))["rows"] for s in range(20)])
    np.testing.assert_array_equal(rows_a, rows_b)
    assert len(np.unique(data.task_ids[rows_a])) == len(data.tasks)  # every task's rows


SMALL_RCE = RCEConfig(cql=CQLConfig(hidden_dims=(32, 32), num_samples=4, cql_alpha=0.0),
                      n_step=1)


def _rce_args(learner, seed=0, b=16, s=8, obs=7, act=3, future=None):
    g = torch.Generator().manual_seed(seed)
    o, a = torch.randn(b, obs, generator=g), torch.rand(b, act, generator=g) * 2 - 1
    nxt, fut = torch.randn(b, obs, generator=g), torch.randn(b, obs, generator=g)
    succ = torch.randn(s, obs, generator=g)
    noise = learner.sample_noise(b, s)
    return o, a, nxt, fut if future is None else future, succ, noise


def test_ceborl_is_rce_plus_term_a():
    rce = RCE(7, 3, SMALL_RCE, seed=0)
    for beta in (0.0, 0.7):
        ceborl = CEBORL(7, 3, SMALL_RCE, 0, beta=beta, mu=("uniform",))
        args_r, args_c = _rce_args(rce), _rce_args(ceborl)
        for x, y in zip(args_r[:5], args_c[:5], strict=True):
            assert torch.equal(x, y)
        loss_r, info_r = rce.losses(*args_r)
        loss_c, info_c = ceborl.losses(*args_c)
        torch.testing.assert_close(info_c["critic/classifier_loss"],
                                   info_r["critic/classifier_loss"])
        obs, actions, noise = args_c[0], args_c[1], args_c[5]
        with torch.no_grad():  # term (a), per critic, from the critics directly
            c_data = torch.sigmoid(ceborl.critic(obs, actions.unsqueeze(1)))[..., 0]
            c_mu = torch.sigmoid(ceborl.critic(obs, noise["uniform"])).mean(-1)
            term = (c_mu - c_data).mean(-1).sum()
        torch.testing.assert_close(loss_c - loss_r, beta * term)
        if beta == 0.0:
            torch.testing.assert_close(loss_c, loss_r)
        rce = RCE(7, 3, SMALL_RCE, seed=0)  # a fresh generator for the next beta


def test_ceborl_term_a_over_the_policys_actions():
    """mu = uniform + pi(s) (Eq. 9's expectation): term (a) averages C over both sources."""
    rce = RCE(7, 3, SMALL_RCE, seed=0)
    ceborl = CEBORL(7, 3, SMALL_RCE, 0, beta=0.7, mu=("uniform", "policy"))
    args = _rce_args(ceborl)
    loss_r, _ = rce.losses(*_rce_args(rce))
    loss_c, info = ceborl.losses(*args)
    obs, actions, noise = args[0], args[1], args[5]
    with torch.no_grad():
        mean, log_std = ceborl.actor(obs)
        a_pi, _ = tanh_gaussian_sample(mean.unsqueeze(1), log_std.unsqueeze(1), noise["obs_eps"])
        c_data = torch.sigmoid(ceborl.critic(obs, actions.unsqueeze(1)))[..., 0]
        c_pi = torch.sigmoid(ceborl.critic(obs, a_pi))
        c_u = torch.sigmoid(ceborl.critic(obs, noise["uniform"]))
        term = ((c_u.sum(-1) + c_pi.sum(-1)) / (c_u.shape[-1] + c_pi.shape[-1]) - c_data)
    torch.testing.assert_close(loss_c - loss_r, 0.7 * term.mean(-1).sum())
    torch.testing.assert_close(info["critic/c_policy_mean"], c_pi.mean())
    with pytest.raises(ValueError, match="mu"):
        CEBORL(7, 3, SMALL_RCE, 0, beta=1.0, mu=("uniform", "gaussian"))
    with pytest.raises(ValueError, match="mu"):
        CEBORL(7, 3, SMALL_RCE, 0, beta=1.0, mu=())


def test_ceborl_refuses_a_second_conservative_weight():
    with pytest.raises(ValueError, match="beta"):
        CEBORL(7, 3, dataclasses.replace(SMALL_RCE, cql=CQLConfig(cql_alpha=0.1)), 0, beta=1.0,
               mu=("uniform",))


def test_one_step_target_reads_only_the_next_state():
    a, b = RCE(7, 3, SMALL_RCE, seed=0), RCE(7, 3, SMALL_RCE, seed=0)
    la, _ = a.losses(*_rce_args(a))
    lb, _ = b.losses(*_rce_args(b, future=torch.full((16, 7), 5.0)))
    assert torch.equal(la, lb)
    ten = dataclasses.replace(SMALL_RCE, n_step=10)
    a, b = RCE(7, 3, ten, seed=0), RCE(7, 3, ten, seed=0)
    la, _ = a.losses(*_rce_args(a))
    lb, _ = b.losses(*_rce_args(b, future=torch.full((16, 7), 5.0)))
    assert not torch.equal(la, lb)


def test_oril_classifier_separates_success_examples_from_unlabeled_data():
    spec = _spec("oril")
    examples = example_observations(spec)
    t = spec.data.tasks.index(TASK)
    source = LearnedClassifier("examples", relabel_own=True, examples=examples,
                               config=ClassifierConfig(steps=300, hidden_dims=(64, 64)))
    source.setup(spec.data, None, seed=0)
    assert source.losses[-1] < 0.5 * source.losses[0]
    p_pos = source.probability(examples[t])
    p_neg = source.probability(spec.data.next_observations)
    auc = (p_pos[:, None] > p_neg[None, :]).mean()
    assert auc > 0.9, auc
    batch = {"next_observations": spec.data.next_observations[:5], "own": np.zeros(5, bool),
             "rows": np.arange(5)}
    np.testing.assert_allclose(source.rewards(batch), p_neg[:5], rtol=1e-5)  # every row


def test_goal_distance_is_minus_the_mean_distance_to_the_goal_batch():
    rng = np.random.default_rng(0)
    goals = {3: rng.normal(size=(5, 4)).astype(np.float32)}
    nxt = rng.normal(size=(6, 4)).astype(np.float32)
    batch = {"next_observations": nxt, "target": np.full(6, 3)}
    source = GoalDistance(goals, goal_batch_size=7)
    source.setup(None, None, seed=1)
    replay = np.random.default_rng()
    replay.bit_generator.state = source.state_dict()["rng"]
    picked = goals[3][replay.integers(0, 5, 7)].astype(np.float64)
    expected = -np.linalg.norm(nxt[:, None].astype(np.float64) - picked[None], axis=-1).mean(1)
    np.testing.assert_allclose(source.rewards(batch), expected, rtol=1e-5, atol=1e-5)
    one = GoalDistance({3: goals[3][:1]}, goal_batch_size=4)  # one goal: -||s' - g|| exactly
    np.testing.assert_allclose(one.rewards(batch),
                               -np.linalg.norm(nxt - goals[3][0], axis=-1), rtol=1e-6)


def test_d_cql_rewards_come_from_the_run_tasks_goal_examples():
    spec = _spec("d-cql")
    m = load_method("d-cql")
    agent = m(run_config(m, "multimodal", "smoke"), spec)
    batch = agent.sample(np.random.default_rng(0))
    assert (batch["rewards"] < 0).all()
    goals = spec.success_examples[TASK].observations
    close = batch["next_observations"][np.argmax(batch["rewards"])]
    far = batch["next_observations"][np.argmin(batch["rewards"])]
    d = lambda x: np.linalg.norm(goals - x, axis=-1).mean()  # noqa: E731
    assert d(close) < d(far)
