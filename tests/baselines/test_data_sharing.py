"""The data-sharing family on the tiny door/drawer dataset: every method trains, relabels right."""

import dataclasses
import functools

import numpy as np
import pytest
import torch

from baselines.components.representation import ACLConfig
from baselines.components.rewards import ClassifierConfig
from benchmark import protocol
from benchmark.agent import AgentSpec, load_method, methods
from benchmark.data import get
from benchmark.evaluate import make_env
from benchmark.runner.loop import load_data
from benchmark.tasks import task_of

FAMILY = ("no-sharing", "sharing-all", "cds", "uds", "cuds", "reward-predictor", "vice", "rce",
          "acl")
ORACLE = {"cds", "sharing-all"}
UNSHARED = {"no-sharing", "acl"}  # ACL uses the other tasks' rows to pretrain, not as training rows
STEPS = 200


def small(config):
    """Shrink networks and batches so hundreds of updates take seconds (behaviour unchanged)."""
    changes = {"batch_size": 32}
    for name, value in vars(config).items():
        if name == "cql":
            changes[name] = dataclasses.replace(value, hidden_dims=(32, 32), num_samples=4)
        if name == "rce":
            changes[name] = dataclasses.replace(value, cql=dataclasses.replace(
                value.cql, hidden_dims=(32, 32), num_samples=4))
        if name == "classifier":
            changes[name] = ClassifierConfig(steps=50, batch_size=32, hidden_dims=(32,))
        if name == "representation":
            changes[name] = ACLConfig(steps=30, batch_size=16, embedding_dim=16,
                                      embedder_hidden=(32,), model_dim=32, key_dim=8)
    return dataclasses.replace(config, **changes)


@functools.cache
def _env_spaces():
    env = make_env(protocol.get("doordrawer", "smoke"))
    spaces = env.observation_space, env.action_space
    env.close()
    return spaces


@functools.cache
def _data(view):
    p = protocol.get("doordrawer", "smoke")
    get(p.dataset_id)  # a fresh machine has an empty cache: regenerate the tiny dataset (~5 s)
    m = next(load_method(n) for n in FAMILY if load_method(n).data.view == view)
    return load_data(m, p, None)[0]


def build(name, seed=0):
    torch.manual_seed(seed)
    m = load_method(name)
    obs_space, act_space = _env_spaces()
    tasks = protocol.get("doordrawer", "smoke").tasks
    spec = AgentSpec("doordrawer", tasks, None, obs_space, act_space, _data(m.data.view), None,
                     seed)
    return m(small(m.build_config()), spec)


def test_every_family_method_is_registered():
    assert set(FAMILY) <= set(methods())


def test_only_oracle_methods_request_the_oracle_view():
    oracle = {name for name in methods() if load_method(name).data.view == "oracle"}
    assert oracle == ORACLE
    for name in FAMILY:
        if name not in ORACLE:
            assert load_method(name).data.view == "labeled"
        assert not load_method(name).data.success_examples


def test_config_defaults_are_the_papers():
    for name in FAMILY:
        c = load_method(name).build_config()
        assert c.batch_size == 256  # App. B.2
        learner = c.cql if hasattr(c, "cql") else c.rce.cql
        assert learner.discount == 0.99 and learner.critic_lr == 3e-4 == learner.actor_lr
        assert learner.cql_alpha == 0.1 and learner.num_samples == 16
        assert (learner.num_critics, learner.tau, learner.temperature) == (2, 0.005, 1.0)
        if hasattr(c, "classifier"):
            assert (c.classifier.steps, c.classifier.lr, c.classifier.batch_size) == (
                1000, 3e-4, 256)
    rce = load_method("rce").build_config().rce
    assert (rce.n_step, rce.entropy_coef, rce.cql.hidden_dims) == (10, 1e-4, (256, 256, 256))
    assert (rce.cql.log_std_min, rce.cql.log_std_max) == (-20.0, 2.0)


@pytest.mark.parametrize("name", FAMILY)
def test_hundreds_of_updates_stay_finite_and_relabel_to_the_target(name):
    agent = build(name)
    rng = np.random.default_rng(0)
    infos = []
    for _ in range(STEPS):
        batch = agent.sample(rng)
        infos.append(agent.update(batch))
    # the relabeled one-hot is the target task, for observation and next observation
    for key in ("observations", "next_observations", "future_observations",
                "success_observations"):
        if key in batch:
            n = len(batch[key])
            target = batch["target"] if n == len(batch["target"]) else np.repeat(
                np.arange(4), n // 4)
            np.testing.assert_array_equal(task_of("doordrawer", batch[key]), target)
    for info in infos:
        assert all(np.isfinite(v) for v in info.values()), info
    assert np.mean([i["critic/loss"] for i in infos[-20:]]) < 1e4
    if name not in UNSHARED:
        assert not batch["own"].all() and batch["own"].any()
    else:
        assert batch["own"].all()
    obs_space, act_space = _env_spaces()
    obs = obs_space.sample()
    for task in protocol.get("doordrawer", "smoke").tasks:
        assert act_space.contains(agent.act(obs, task))


@pytest.mark.parametrize("name", ["cds", "cuds"])
def test_sharing_weights_are_in_unit_interval_and_own_rows_are_one(name):
    agent = build(name)
    rng = np.random.default_rng(1)
    for _ in range(30):
        agent.update(agent.sample(rng))
    batch = agent.sample(rng)
    obs, act = torch.from_numpy(batch["observations"]), torch.from_numpy(batch["actions"])
    own = torch.from_numpy(batch["own"])
    w = agent.sharing.weights(lambda: agent.learner.q_values(obs, act), own, 4)
    assert ((w >= 0) & (w <= 1)).all()
    assert (w[own] == 1).all() and (w[~own] < 1).any()
    assert agent.sharing.tau.value > 0


def test_uds_shares_with_reward_exactly_zero_and_keeps_own_rewards():
    agent = build("uds")
    data = _data("labeled")
    rng = np.random.default_rng(2)
    for _ in range(20):
        b = agent.sample(rng)
        own = b["own"]
        assert (b["rewards"][~own] == 0.0).all()
        np.testing.assert_array_equal(b["rewards"][own], data.rewards[b["rows"][own]])
        assert (data.task_ids[b["rows"][~own]] != b["target"][~own]).all()


def test_oracle_rewards_are_the_target_tasks():
    agent = build("sharing-all")
    oracle = _data("oracle")
    b = agent.sample(np.random.default_rng(3))
    np.testing.assert_array_equal(b["rewards"], oracle.rewards[b["rows"], b["target"]])


def test_vice_and_reward_predictor_label_with_the_classifier():
    rp, vice = build("reward-predictor"), build("vice")
    data = _data("labeled")
    b = rp.sample(np.random.default_rng(4))
    own = b["own"]
    np.testing.assert_array_equal(b["rewards"][own], data.rewards[b["rows"][own]])
    assert ((b["rewards"] >= 0) & (b["rewards"] <= 1)).all()
    b = vice.sample(np.random.default_rng(4))
    p = vice.reward_source.probability(b["next_observations"])
    np.testing.assert_array_equal(b["rewards"], p.astype(np.float32))  # all rows, own included


def test_acl_trains_its_critic_on_a_frozen_pretrained_embedding():
    from baselines.components.representation import PretrainedEmbedding

    agent = build("acl")
    learner = agent.learner
    assert isinstance(learner.encoder, PretrainedEmbedding)
    assert learner.obs_dim == 16 + 4  # the embedding, then door/drawer's 4-task indicator
    agent.pretrained()
    encoder = {k: v.clone() for k, v in learner.encoder.state_dict().items()}
    critic = {k: v.clone() for k, v in learner.critic.state_dict().items()}
    rng = np.random.default_rng(0)
    for _ in range(20):
        agent.update(agent.sample(rng))
    for k, v in learner.encoder.state_dict().items():
        torch.testing.assert_close(v, encoder[k], rtol=0, atol=0)
    assert any(not torch.equal(v, critic[k]) for k, v in learner.critic.state_dict().items())


def test_acl_pretrains_once_and_a_resumed_agent_loads_the_embedding(monkeypatch):
    import baselines.acl

    calls = []
    real = baselines.acl.pretrain_acl

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(baselines.acl, "pretrain_acl", counted)
    a = build("acl")
    assert not calls  # built without pretraining: it waits for the first batch
    rng = np.random.default_rng(0)
    a.update(a.sample(rng))
    assert len(calls) == 1
    state = a.state_dict()
    b = build("acl", seed=5)
    b.load_state_dict(state)
    info = b.update(b.sample(rng))
    assert len(calls) == 1 and info["acl/loss_final"] == state["pretraining"]["acl/loss_final"]
    for k, v in b.learner.encoder.state_dict().items():
        torch.testing.assert_close(v, a.learner.encoder.state_dict()[k], rtol=0, atol=0)
