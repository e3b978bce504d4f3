"""The in-memory episode record that generators produce and the MCAP writer stores.

An `Episode` holds everything the suite records about one rollout of a behaviour policy. The
oracle fields (`rewards`, `successes`) are kept here so the writer can put them on their own
topic; nothing that reads a dataset through `benchmark.data.load` sees them unless its view
grants them.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Behaviour:
    """A behaviour policy as named in a dataset spec.

    Attributes:
        policy: Domain-specific policy name, e.g. ``"expert"`` or ``"random"``.
        noise: Standard deviation of Gaussian action noise added before clipping to [-1, 1].
        weight: Relative frequency of this behaviour within its group of episodes.
        params: Extra policy parameters (e.g. ``{"truncate": 0.5}``), domain-specific.
    """

    policy: str
    noise: float = 0.0
    weight: float = 1.0
    params: tuple[tuple[str, float], ...] = ()

    @property
    def name(self) -> str:
        """A stable human-readable label stored with each episode."""
        extra = "".join(f",{k}={v:g}" for k, v in self.params)
        return f"{self.policy}(noise={self.noise:g}{extra})"

    def param(self, key: str, default: float) -> float:
        """Return the extra parameter `key`, or `default` when the spec does not set it."""
        return dict(self.params).get(key, default)

    def check(self, domain: str, task: str, tasks: Sequence[str],
              params: Mapping[str, Collection[str]]) -> None:
        """Refuse a task, policy or parameter a domain's roller does not know.

        Args:
            domain: Named in the messages.
            task: The episode's task; must be one of `tasks`.
            tasks: The domain's tasks.
            params: Policy name -> the parameters it accepts (its keys are the domain's policies).

        Raises:
            ValueError: Unknown task, policy or parameter (the message lists the known ones).
        """
        if task not in tasks:
            raise ValueError(f"unknown {domain} task {task!r}; expected {tuple(tasks)}")
        if self.policy not in params:
            raise ValueError(f"unknown {domain} behaviour {self.policy!r}; use {tuple(params)}")
        unknown = {k for k, _ in self.params} - set(params[self.policy])
        if unknown:
            raise ValueError(f"unknown params {sorted(unknown)} for behaviour {self.policy!r}")


@dataclass
class Episode:
    """One recorded rollout.

    Shapes use T for the number of agent steps and K for the number of tasks in the domain.

    Attributes:
        task_id: Index of the task the behaviour policy was performing.
        reset_seed: The seed passed to ``env.reset(seed=...)``.
        policy: `Behaviour.name` of the behaviour policy.
        observations: (T+1, obs_dim) float32, including the observation after the last step.
        actions: (T, act_dim) float32 actions actually applied (after noise and clipping).
        terminated: (T,) bool, the MDP ended (e.g. AntMaze goal reached).
        truncated: (T,) bool, the episode was cut by the time limit.
        rewards: (T, K) float32 oracle reward of every task for each transition.
        successes: (T, K) bool oracle success of every task after each transition.
        images: Optional (T+1, H, W, 3) uint8 RGB frames aligned with `observations`.
    """

    task_id: int
    reset_seed: int
    policy: str
    observations: np.ndarray
    actions: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    rewards: np.ndarray
    successes: np.ndarray
    images: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.actions)
        checks = {
            "observations": (len(self.observations), n + 1),
            "terminated": (len(self.terminated), n),
            "truncated": (len(self.truncated), n),
            "rewards": (len(self.rewards), n),
            "successes": (len(self.successes), n),
        }
        if self.images is not None:
            checks["images"] = (len(self.images), n + 1)
        for field, (got, want) in checks.items():
            if got != want:
                raise ValueError(f"Episode.{field} has {got} rows, expected {want}")

    @classmethod
    def from_steps(
        cls,
        *,
        task_id: int,
        reset_seed: int,
        policy: str,
        observations: list,
        actions: list,
        terminated: list,
        truncated: list,
        successes: list,
        images: list | None = None,
    ) -> Episode:
        """Build an episode from per-step lists, with reward = success (the Meta-World suites).

        `observations` (and `images`) hold T+1 entries, the others T; `successes` holds the
        (K,) success vector of every task after each step.
        """
        succ = np.array(successes, dtype=bool).reshape(len(actions), -1)
        return cls(
            task_id=task_id,
            reset_seed=reset_seed,
            policy=policy,
            observations=np.array(observations, dtype=np.float32),
            actions=np.array(actions, dtype=np.float32),
            terminated=np.array(terminated, dtype=bool),
            truncated=np.array(truncated, dtype=bool),
            rewards=succ.astype(np.float32),
            successes=succ,
            images=None if images is None else np.array(images, dtype=np.uint8),
        )

    @property
    def length(self) -> int:
        """Number of transitions."""
        return len(self.actions)


def record_episode(
    env: Any,
    act: Callable[[int], np.ndarray],
    observation: Any,
    max_steps: int,
    *,
    task_id: int,
    reset_seed: int,
    policy: str,
    observe: Callable[[Any], tuple[np.ndarray, np.ndarray | None]] | None = None,
) -> Episode:
    """Step `env` with ``act(t)`` from its reset `observation` and record the episode.

    The one rollout loop of every domain's roller: at most `max_steps` steps, ending at the
    first terminated or truncated step; reward = success (`Episode.from_steps`). `observe` maps an
    observation to ``(state, frame or None)`` (default: the observation itself, no frame).
    """
    observe = observe or (lambda o: (o, None))
    state, frame = observe(observation)
    states, frames = [state], [frame]
    actions, successes, terminated, truncated = [], [], [], []
    for t in range(max_steps):
        action = act(t)
        observation, _, term, trunc, info = env.step(action)
        state, frame = observe(observation)
        states.append(state)
        frames.append(frame)
        actions.append(action)
        successes.append(info["successes"])
        terminated.append(term)
        truncated.append(trunc)
        if term or trunc:
            break
    return Episode.from_steps(
        task_id=task_id, reset_seed=reset_seed, policy=policy, observations=states,
        actions=actions, terminated=terminated, truncated=truncated, successes=successes,
        images=None if frames[0] is None else frames,
    )
