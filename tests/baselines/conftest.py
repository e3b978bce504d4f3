"""Shared fixtures of the baseline tests."""

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_thread():
    """Train on one torch thread, then restore the setting.

    A 2-core machine shared by many processes: 2 torch threads are many times slower than 1.
    """
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def toy_spec():
    """A factory of (AgentSpec, env) for a method on the toy suite's smoke protocol.

    The spec carries the method's own data view and success examples, as the runner builds it;
    the caller closes the env.
    """
    from benchmark import protocol
    from benchmark.agent import AgentSpec
    from benchmark.evaluate import make_env
    from benchmark.runner.loop import load_data

    def build(method, seed: int = 0):
        p = protocol.get("toy", "smoke")
        data, examples, _ = load_data(method, p, None)
        env = make_env(p)
        return AgentSpec(suite="toy", tasks=p.tasks, task=None,
                         observation_space=env.observation_space,
                         action_space=env.action_space, data=data, success_examples=examples,
                         seed=seed), env

    return build
