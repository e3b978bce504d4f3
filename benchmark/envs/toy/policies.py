"""Behaviour policies and the `Roller` of the toy domain.

Policies (``Behaviour.policy``):
    ``expert``: a proportional controller toward the task's goal, ``clip(5 (goal - xy) + noise
        N(0, noise^2))``.
    ``random``: uniform actions in [-1, 1]^2.
No extra parameters. ``seed`` seeds both the env reset and the policy noise.
"""

from __future__ import annotations

import numpy as np

from benchmark.data.episode import Behaviour, Episode, record_episode
from benchmark.envs.toy import EPISODE_STEPS, TASKS
from benchmark.envs.toy.env import GOALS, ToyReachEnv

POLICIES = ("expert", "random")
"""Behaviour policy names this domain understands."""
_GAIN = 5.0


class Roller:
    """Rolls out behaviour policies in one toy env (``images`` must be False)."""

    def __init__(self, images: bool = False) -> None:
        self.env = ToyReachEnv(images=images)

    def rollout(self, task: str, behaviour: Behaviour, seed: int) -> Episode:
        """One 20-step episode of `behaviour` on `task` from ``reset(seed=seed)``."""
        behaviour.check("toy", task, TASKS, {policy: () for policy in POLICIES})
        task_id = TASKS.index(task)
        rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
        obs, _ = self.env.reset(seed=seed, options={"task": task})

        def act(t: int) -> np.ndarray:
            if behaviour.policy == "expert":
                action = _GAIN * (GOALS[task_id] - self.env.position)
                action = action + behaviour.noise * rng.normal(size=2)
            else:
                action = rng.uniform(-1.0, 1.0, 2)
            return np.clip(action, -1.0, 1.0).astype(np.float32)

        return record_episode(self.env, act, obs, EPISODE_STEPS, task_id=task_id,
                              reset_seed=seed, policy=behaviour.name)

    def close(self) -> None:
        """Release the env."""
        self.env.close()
