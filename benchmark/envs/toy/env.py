"""The toy point-mass env: reach x = -0.5 (``left``) or x = +0.5 (``right``) within 0.1.

A point in the plane moves by ``0.1 * clip(action, -1, 1)`` per step; the observation is
``(x, y, one-hot task)``; 20 steps, never terminated, reward = success of the current task;
``info["successes"]`` holds every task's success (the oracle the generator records).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from benchmark.envs.toy import EPISODE_STEPS, TASKS

GOALS = np.array([[-0.5, 0.0], [0.5, 0.0]], dtype=np.float32)
"""Goal of each task, in task-id order."""
RADIUS = 0.1
"""Success radius around the goal."""


class ToyReachEnv(gym.Env):
    """Point mass; ``reset(options={"task": ...})`` switches task; ``info["success"]``."""

    metadata = {"render_modes": []}

    def __init__(self, task: str = TASKS[0], images: bool = False) -> None:
        if images:
            raise ValueError("the toy domain has no images")
        self.task = self._task_id(task)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2 + len(TASKS),), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._pos = np.zeros(2, np.float32)
        self._t = 0

    @staticmethod
    def _task_id(task: str) -> int:
        if task not in TASKS:
            raise ValueError(f"unknown toy task {task!r}; expected one of {TASKS}")
        return TASKS.index(task)

    def _obs(self) -> np.ndarray:
        onehot = np.eye(len(TASKS), dtype=np.float32)[self.task]
        return np.concatenate([self._pos, onehot]).astype(np.float32)

    def successes(self) -> np.ndarray:
        """(K,) bool: whether the point is within `RADIUS` of each task's goal."""
        return np.linalg.norm(GOALS - self._pos, axis=1) <= RADIUS

    @property
    def position(self) -> np.ndarray:
        """The point's position (privileged, for the scripted behaviour policy)."""
        return self._pos.copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start uniformly in [-0.2, 0.2]^2, drawn from the reset seed's generator only."""
        super().reset(seed=seed)
        if options and "task" in options:
            self.task = self._task_id(options["task"])
        self._pos = self.np_random.uniform(-0.2, 0.2, 2).astype(np.float32)
        self._t = 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        """Move by 0.1 * clipped action."""
        self._pos = (self._pos + 0.1 * np.clip(action, -1, 1)).astype(np.float32)
        self._t += 1
        successes = self.successes()
        success = bool(successes[self.task])
        info = {"success": success, "successes": successes}
        return self._obs(), float(success), False, self._t >= EPISODE_STEPS, info
