"""Behaviour policies and the `Roller` of the Meta-World door/drawer domain.

A `Roller` holds one `DoorDrawerEnv` (the MuJoCo model compiles once) and turns
``(task, Behaviour, seed)`` into an `Episode` of exactly 200 transitions.

Behaviours (``Behaviour.policy``; ``noise`` is the std of Gaussian noise added to the policy's
action before clipping to [-1, 1]):

``expert``
    Meta-World's scripted ``Sawyer<Task>V3Policy``, fed the 39-d observation layout it expects
    (its object, its goal) built from privileged simulator state
    (`DoorDrawerEnv.expert_observation`). Params:

    - ``truncate`` (default 1.0): fraction of the 200 steps the expert acts for; from step
      ``round(truncate * 200)`` on, actions are uniform random (no noise). Gives failures that got
      part of the way, e.g. a door left half open.
    - ``other_task`` (default -1 = the episode's own task): index into `DOORDRAWER_TASKS` of the
      task whose expert acts, while the env (start state, one-hot, rewards) is the episode's task.
      E.g. the drawer-open expert in a door-open episode covers drawer states inside door-open
      data.

``random``
    Uniform random actions in [-1, 1]^4 (``noise`` is ignored).

``waypoints``
    Wide-coverage exploration: the hand visits ``segments`` (param, default 4) points drawn
    uniformly in the hand box, one per equal slice of the episode, with a proportional controller
    (gain 10) and a gripper effort drawn uniformly per slice; plus ``noise``. It sweeps the
    workspace and bumps into the door and the drawer, unlike uniform random actions, which keep
    the hand within about 10 cm of its start.

Every behaviour also takes ``start`` (default -1 = the episode's own task): index into
`DOORDRAWER_TASKS` of the task whose start configuration (hand start, door angle, drawer
position; `DoorDrawerEnv.reset`'s ``start`` option) the episode begins from, while its task
(one-hot, rewards) stays. E.g. uniform random actions from door-close's start inside door-open
data put reward-0 door-open transitions at the very states the door-close demonstrations start
from (multitask-v2).

Every behaviour also takes ``attempts`` (default 1): roll out up to that many times and return
the first episode whose task was solved at some step (rejection sampling; the last attempt if none
was). Attempt k > 0 resets with a seed derived from ``(seed, k)`` of the same parity as ``seed``
(the generator keeps transitions seeds even and success-example seeds odd), recorded as the
episode's ``reset_seed``, so it replays with ``attempts = 1``. The demonstration groups use it:
the data-sharing paper's demos are optimal, and Meta-World's drawer-open expert fails a few
percent of starts (it drops onto the handle before it is aligned).

Seeding: ``seed`` is passed to ``env.reset(seed=seed)`` and seeds the policy's generator. The
policy draws from ``np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])``, a child
stream of the same seed: seeding the policy with ``default_rng(seed)`` itself would replay the very
numbers the env drew for its initial state (gymnasium seeds PCG64 the same way), coupling the
first actions to the start positions. Same seed -> identical episode arrays.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from metaworld.policies import (
    SawyerDoorCloseV3Policy,
    SawyerDoorOpenV3Policy,
    SawyerDrawerCloseV3Policy,
    SawyerDrawerOpenV3Policy,
)

from benchmark.data.episode import Behaviour, Episode, record_episode
from benchmark.envs.doordrawer import TASKS as DOORDRAWER_TASKS
from benchmark.envs.doordrawer.env import EPISODE_STEPS, HAND_HIGH, HAND_LOW, DoorDrawerEnv

POLICIES = ("expert", "random", "waypoints")
"""Behaviour policy names this domain understands."""

_EXPERTS = {
    "door-open": SawyerDoorOpenV3Policy,
    "door-close": SawyerDoorCloseV3Policy,
    "drawer-open": SawyerDrawerOpenV3Policy,
    "drawer-close": SawyerDrawerCloseV3Policy,
}
_PARAMS = {
    "expert": {"truncate", "other_task", "attempts", "start"},
    "random": {"attempts", "start"},
    "waypoints": {"segments", "attempts", "start"},
}
_WAYPOINT_GAIN = 10.0


def retry_seed(seed: int, attempt: int) -> int:
    """The reset seed of rejection-sampling attempt `attempt` (0 gives `seed` itself).

    Derived with ``SeedSequence(seed, spawn_key=(attempt,))`` into 62 bits (fits int64 records),
    keeping the parity of `seed`.
    """
    if attempt == 0:
        return seed
    state = np.random.SeedSequence(seed, spawn_key=(attempt,)).generate_state(1, np.uint64)[0]
    return 2 * (int(state) >> 2) + (seed & 1)


class Roller:
    """Rolls out behaviour policies in one door/drawer env.

    Args:
        images: Also record 64x64 RGB frames (``Episode.images``); rendering costs most of the
            time of a rollout, so leave it off for state-only datasets.
    """

    def __init__(self, images: bool = False) -> None:
        self.images = images
        self.env = DoorDrawerEnv(render_mode="rgb_array" if images else None)
        self._experts = {task: cls() for task, cls in _EXPERTS.items()}

    def rollout(self, task: str, behaviour: Behaviour, seed: int) -> Episode:
        """Run one 200-step episode of `behaviour` on `task` from ``reset(seed=seed)``.

        Args:
            task: One of `DOORDRAWER_TASKS`.
            behaviour: The behaviour policy (see the module docstring).
            seed: Seeds the env reset and the policy's noise (non-negative).

        Returns:
            The recorded episode, with oracle rewards and successes of all four tasks.
        """
        attempts = int(behaviour.param("attempts", 1))
        if attempts < 1:
            raise ValueError("attempts must be >= 1")
        for attempt in range(attempts):
            episode = self._rollout(task, behaviour, retry_seed(seed, attempt))
            if episode.successes[:, episode.task_id].any():
                break
        return episode

    def _rollout(self, task: str, behaviour: Behaviour, seed: int) -> Episode:
        act = self._policy(task, behaviour, seed)
        env = self.env
        options = {"task": task}
        start = int(behaviour.param("start", -1))
        if start >= 0:
            options["start"] = DOORDRAWER_TASKS[start]
        obs, _ = env.reset(seed=seed, options=options)
        with warnings.catch_warnings():
            # Meta-World's move() warns whenever a gain saturates the action; it always does.
            warnings.simplefilter("ignore")
            return record_episode(
                env, act, obs, EPISODE_STEPS, task_id=DOORDRAWER_TASKS.index(task),
                reset_seed=seed, policy=behaviour.name,
                observe=(lambda o: (o, env.render())) if self.images else None)

    def _policy(self, task: str, behaviour: Behaviour, seed: int) -> Callable[[int], np.ndarray]:
        """Return ``act(t) -> (4,) float32`` for this episode (reads the env's current state)."""
        behaviour.check("door/drawer", task, DOORDRAWER_TASKS, _PARAMS)
        if not -1 <= int(behaviour.param("start", -1)) < len(DOORDRAWER_TASKS):
            raise ValueError(f"start must be -1 or < {len(DOORDRAWER_TASKS)}")
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        noise = float(behaviour.noise)
        env = self.env

        def noisy(a: np.ndarray) -> np.ndarray:
            if noise > 0:
                a = a + rng.normal(0.0, noise, size=4)
            return np.clip(a, -1.0, 1.0).astype(np.float32)

        def uniform() -> np.ndarray:
            return rng.uniform(-1.0, 1.0, size=4).astype(np.float32)

        if behaviour.policy == "random":
            return lambda t: uniform()

        if behaviour.policy == "waypoints":
            segments = int(behaviour.param("segments", 4))
            if segments < 1:
                raise ValueError("waypoints: segments must be >= 1")
            targets = rng.uniform(HAND_LOW, HAND_HIGH, size=(segments, 3))
            grips = rng.uniform(-1.0, 1.0, size=segments)
            length = -(-EPISODE_STEPS // segments)

            def waypoints(t: int) -> np.ndarray:
                k = t // length
                delta = _WAYPOINT_GAIN * (targets[k] - env.hand_position)
                return noisy(np.append(delta, grips[k]))

            return waypoints

        truncate = float(behaviour.param("truncate", 1.0))
        if not 0.0 <= truncate <= 1.0:
            raise ValueError("expert: truncate must lie in [0, 1]")
        other = int(behaviour.param("other_task", -1))
        if not -1 <= other < len(DOORDRAWER_TASKS):
            raise ValueError(f"expert: other_task must be -1 or < {len(DOORDRAWER_TASKS)}")
        expert_task = task if other < 0 else DOORDRAWER_TASKS[other]
        expert = self._experts[expert_task]
        switch = round(truncate * EPISODE_STEPS)

        def scripted(t: int) -> np.ndarray:
            if t >= switch:
                return uniform()
            return noisy(expert.get_action(env.expert_observation(expert_task)))

        return scripted
