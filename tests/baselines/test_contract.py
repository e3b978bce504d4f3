"""The Agent contract, over every registered method (and the example outside method)."""

import dataclasses
import io

import numpy as np
import pytest
import torch

from benchmark.agent import VIEWS, Agent, Method, load_method, methods
from benchmark.evaluate import evaluate

TARGETS = sorted(methods().values()) + ["examples.my_method.method:make"]


SMALL = {"batch_size": 16,
         "representation": {"steps": 20, "batch_size": 8, "embedding_dim": 16,
                            "embedder_hidden": [16], "model_dim": 16, "key_dim": 4}}
"""Test-sized settings, each applied where the method has the field (ACL's 200k-step
pretraining of a 256-wide transformer would take hours)."""


def _config(method: Method):
    """Paper defaults, with a small batch and pretraining where the method has them (fast)."""
    names = {f.name for f in dataclasses.fields(method.config)}
    return method.build_config({k: v for k, v in SMALL.items() if k in names})


def _train(agent, rng, steps):
    infos = [agent.update(agent.sample(rng)) for _ in range(steps)]
    return infos


@pytest.fixture(params=TARGETS)
def method(request):
    return load_method(request.param)


def test_method_declares_config_and_view(method):
    assert isinstance(method, Method)
    assert dataclasses.is_dataclass(method.config) and method.config.__dataclass_params__.frozen
    assert method.data.view in VIEWS
    method.build_config()  # every field has a (paper) default
    if dataclasses.fields(method.config):
        with pytest.raises(ValueError, match="no field"):
            method.build_config({"definitely_not_a_field": 1})


def test_registry_names_match_method_names():
    for name, target in methods().items():
        assert load_method(target).name == name
        assert load_method(name) is load_method(target)


def test_agent_contract(method, toy_spec):
    torch.manual_seed(0)
    spec, env = toy_spec(method)
    agent = method(_config(method), spec)
    assert isinstance(agent, Agent)
    infos = _train(agent, np.random.default_rng(0), 200)  # a few hundred updates on the toy data
    for info in infos:
        assert isinstance(info, dict)
        assert all(isinstance(k, str) and isinstance(v, float) for k, v in info.items())
        assert all(np.isfinite(v) for v in info.values()), info
    obs, _ = env.reset(seed=0, options={"task": "left"})
    action = agent.act(obs, "left")
    assert action.shape == env.action_space.shape
    assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    outcomes = evaluate(agent.act, env, "right", [1, 2])
    assert [o.reset_seed for o in outcomes] == [1, 2]


def test_state_dict_restores_training_bit_for_bit(method, toy_spec):
    torch.manual_seed(0)
    spec, env = toy_spec(method)
    a = method(_config(method), spec)
    rng = np.random.default_rng(0)
    _train(a, rng, 2)
    buf = io.BytesIO()  # through bytes, as the runner's checkpoints are
    torch.save(a.state_dict(), buf)
    buf.seek(0)
    state = torch.load(buf, weights_only=False)
    torch_state, rng_state = torch.get_rng_state(), rng.bit_generator.state

    torch.manual_seed(123)  # a differently initialised agent, then restored
    b = method(_config(method), dataclasses.replace(spec, seed=99))
    b.load_state_dict(state)
    rng_b = np.random.default_rng()
    rng_b.bit_generator.state = rng_state

    info_a = _train(a, rng, 2)
    torch.set_rng_state(torch_state)
    info_b = _train(b, rng_b, 2)
    assert info_a == info_b
    obs, _ = env.reset(seed=3, options={"task": "left"})
    np.testing.assert_array_equal(a.act(obs, "left"), b.act(obs, "left"))


def test_runner_grants_only_the_declared_view(method, toy_spec):
    spec, _ = toy_spec(method)
    if method.data.view == "unlabeled":
        assert spec.data.rewards is None and spec.data.reward_mask is None
    if not method.data.success_examples:
        assert spec.success_examples is None
