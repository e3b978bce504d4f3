"""A single-task agent (K = 1, no task indicator) is a first-class case of the CQL and RCE agents.

The multimodal suite's observations carry no task indicator and each run trains one task, so the
later example-based methods compose the same agents with K = 1: nothing may be relabeled and
`benchmark.tasks` must not be asked to.
"""

import dataclasses
import io

import gymnasium as gym
import numpy as np
import pytest
import torch

import baselines.learners.multitask as multitask
from baselines.components.rewards import OwnRewards, ZeroShared
from baselines.components.sharing import NoSharing, ShareAll
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.multitask import MultiTaskCQL
from baselines.learners.rce import Config as RCEConfig
from baselines.learners.rce import MultiTaskRCE
from benchmark import protocol
from benchmark import tasks as T
from benchmark.agent import AgentSpec
from benchmark.data import Transitions

TASKS = protocol.get("multimodal", "cpu").tasks
TASK = TASKS[0]
SMALL = CQLConfig(hidden_dims=(32, 32), num_samples=4)
OBS = gym.spaces.Box(-np.inf, np.inf, (39,), np.float32)
ACT = gym.spaces.Box(-1, 1, (4,), np.float32)


@pytest.fixture(autouse=True)
def no_relabeling(monkeypatch):
    """Any call that would read or write a task indicator fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError("a single-task agent without an indicator called benchmark.tasks")

    for name in ("condition_on_task", "task_of", "task_indicator"):
        monkeypatch.setattr(T, name, refuse)
    monkeypatch.setattr(multitask, "condition_on_task", refuse)


def _data(episodes=4, steps=20, seed=0):
    """A tiny multimodal-like dataset: 5 tasks' episodes, the run's task labeled (x' > 0.5)."""
    rng = np.random.default_rng(seed)
    n = len(TASKS) * episodes * steps
    task_ids = np.repeat(np.arange(len(TASKS)), episodes * steps)
    obs = rng.normal(size=(n, 39)).astype(np.float32)
    nxt = rng.normal(size=(n, 39)).astype(np.float32)
    own = task_ids == 0
    rewards = np.where(own, (nxt[:, 0] > 0.5).astype(np.float32), np.nan).astype(np.float32)
    return Transitions(
        dataset_id="test/single-v0", view=f"labeled:{TASK}", tasks=TASKS, observations=obs,
        actions=rng.uniform(-1, 1, (n, 4)).astype(np.float32), next_observations=nxt,
        terminated=np.zeros(n, bool), truncated=(np.arange(n) % steps) == steps - 1,
        task_ids=task_ids.astype(np.int64), episode_ids=np.arange(n) // steps, rewards=rewards,
        reward_mask=own)


def _spec(seed=0):
    return AgentSpec("multimodal", TASKS, TASK, OBS, ACT, _data(), None, seed)


BUILDERS = {
    "cql-own": lambda spec: MultiTaskCQL(spec, OwnRewards(), NoSharing(), SMALL, 32),
    "cql-shared": lambda spec: MultiTaskCQL(spec, ZeroShared(), ShareAll(), SMALL, 32),
    "rce": lambda spec: MultiTaskRCE(spec, RCEConfig(cql=SMALL), 32, 0.0),
}


def _train(agent, rng, steps):
    return [agent.update(agent.sample(rng)) for _ in range(steps)]


@pytest.mark.parametrize("kind", BUILDERS)
def test_single_task_agent_trains_and_round_trips(kind):
    torch.manual_seed(0)
    spec = _spec()
    a = BUILDERS[kind](spec)
    assert a.tasks == (TASK,) and a.relabel is None
    rng = np.random.default_rng(0)
    infos = _train(a, rng, 300)
    for info in infos:
        assert all(np.isfinite(v) for v in info.values()), info
    batch = a.sample(np.random.default_rng(1))
    assert (batch["target"] == 0).all()
    rows = batch["rows"][batch["own"]]
    assert (spec.data.task_ids[rows] == 0).all()
    if kind == "cql-own":
        assert batch["own"].all()
    if kind == "cql-shared":  # other tasks' rows, shared as they are, with reward 0
        assert not batch["own"].all() and (batch["rewards"][~batch["own"]] == 0).all()
        np.testing.assert_array_equal(batch["observations"],
                                      spec.data.observations[batch["rows"]])
    obs = OBS.sample()
    action = a.act(obs, TASK)
    assert action.shape == (4,) and ACT.contains(action)

    buf = io.BytesIO()
    torch.save(a.state_dict(), buf)
    buf.seek(0)
    b = BUILDERS[kind](dataclasses.replace(spec, seed=7))
    b.load_state_dict(torch.load(buf, weights_only=False))
    rng_b = np.random.default_rng()
    rng_b.bit_generator.state = rng.bit_generator.state
    assert _train(a, rng, 3) == _train(b, rng_b, 3)
    np.testing.assert_array_equal(a.act(obs, TASK), b.act(obs, TASK))


def test_several_tasks_without_an_indicator_are_refused():
    spec = dataclasses.replace(_spec(), task=None)
    with pytest.raises(ValueError, match="task indicator"):
        BUILDERS["cql-own"](spec)
