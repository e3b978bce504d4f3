import numpy as np
import torch

from baselines import bc
from benchmark import protocol
from benchmark.agent import AgentSpec
from benchmark.evaluate import evaluate, make_env
from benchmark.runner.loop import load_data


def test_config_defaults_are_the_papers():
    c = bc.Config()
    assert c.lr == 3e-4 and c.batch_size == 256  # example-based paper, App. B.2


def test_bc_learns_the_toy_tasks():
    torch.manual_seed(0)
    p = protocol.get("toy", "smoke")
    data, _, _ = load_data(bc.make, p, None)
    env = make_env(p)
    agent = bc.make(bc.Config(), AgentSpec("toy", p.tasks, None, env.observation_space,
                                           env.action_space, data, None, 0))
    rng = np.random.default_rng(0)
    first = agent.update(agent.sample(rng))["actor/bc_mse"]
    for _ in range(300):
        last = agent.update(agent.sample(rng))["actor/bc_mse"]
    assert last < 0.8 * first
    for task in p.tasks:
        outcomes = evaluate(agent.act, env, task, range(10))
        assert np.mean([o.success for o in outcomes]) >= 0.8
