"""Behaviour policies and the `Roller` of the multimodal Meta-World domain.

A `Roller` holds one `MultimodalEnv` (the MuJoCo model compiles once) and turns
``(task, Behaviour, seed)`` into an `Episode` of exactly 50 agent steps (action repeat 4).
``Episode.observations`` is the env's state vector (`STATE_LAYOUT`, 39-d); with
``images=True`` ``Episode.images`` holds the 64x64 camera frames aligned with it. Rewards and
successes are the oracle ``float(success)`` / success of all five tasks.

CEBORL collected its data from SAC agents' checkpoints (Sec. 5.1), which are not public. We
replace them with Meta-World's scripted experts, degraded in graded ways so that each task's
data mixes successes with near misses that really went for that task's object (the door data
moves to the door, the lever data to the lever), as checkpoint data of a learning agent does.

Behaviours (``Behaviour.policy``; ``noise`` is the std of Gaussian noise added to the policy's
action before clipping to [-1, 1]):

``expert``
    Meta-World's scripted ``Sawyer<Task>V3Policy``, fed the 39-d observation layout it expects
    (its object, its goal) built from privileged simulator state
    (`MultimodalEnv.expert_observation`). One expert action per agent step, repeated 4 times by
    the env. Params:

    - ``truncate`` (default 1.0): fraction of the 50 steps the expert acts for; from step
      ``round(truncate * 50)`` on the actions are uniform random. Set just below the expert's
      time to success it gives "stopped short" failures (a door half open, a lever half up).
    - ``offset`` (default 0.0, m): the expert sees its object displaced by a fixed random vector
      of this length (direction uniform on the sphere, drawn once per episode), so it reaches
      for the wrong spot: grazes the handle, pushes the puck off-centre, turns the dial a bit.
    - ``noise`` as above; large ``noise`` (0.5..1.5) gives a graded mix of slow successes and
      failures on the way.

``random``
    Uniform random actions in [-1, 1]^4 (``noise`` is ignored). The hand wanders near its start.

Dataset mixtures (``datasets/multimodal/replay-v1/spec.toml``). Every task's group mixes five
behaviours: the expert with noise 0.1 (solves the task in 93-100% of episodes), the expert with
a task-specific large noise (graded: 24-66% succeed), the expert truncated a little before
its usual time to success (stopped short), the expert aiming 3-6 cm off its object (grazes or
misses it), and uniform random actions (task-agnostic, like an early checkpoint). The weights
are set per task from the measured success rate of each behaviour, so that each task's success
rate lands near CEBORL's (App. B.1: 28-35%); the spec file lists the measured rates.

Seeding: ``seed`` is passed to ``env.reset(seed=seed)`` and seeds the policy's generator
``np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])``, a child stream of the
same seed: ``default_rng(seed)`` itself would replay the numbers the env drew for its initial
state (gymnasium seeds PCG64 the same way). Same seed -> identical episode arrays (images
included).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from metaworld.policies import (
    SawyerDialTurnV3Policy,
    SawyerDoorOpenV3Policy,
    SawyerDrawerOpenV3Policy,
    SawyerLeverPullV3Policy,
    SawyerPlateSlideV3Policy,
)

from benchmark.data.episode import Behaviour, Episode, record_episode
from benchmark.envs.multimodal import TASKS as MULTIMODAL_TASKS
from benchmark.envs.multimodal.env import AGENT_STEPS, MultimodalEnv

POLICIES = ("expert", "random")
"""Behaviour policy names this domain understands."""

_EXPERTS = {
    "dial-turn": SawyerDialTurnV3Policy,
    "door-open": SawyerDoorOpenV3Policy,
    "drawer-open": SawyerDrawerOpenV3Policy,
    "lever-pull": SawyerLeverPullV3Policy,
    "plate-slide": SawyerPlateSlideV3Policy,
}
_PARAMS = {"expert": {"truncate", "offset"}, "random": set()}


class Roller:
    """Rolls out behaviour policies in one multimodal env.

    Args:
        images: Also record 64x64 RGB frames (``Episode.images``); rendering costs most of the
            time of a rollout.
    """

    def __init__(self, images: bool = True) -> None:
        self.images = images
        self.env = MultimodalEnv(images=images)
        self._experts = {task: cls() for task, cls in _EXPERTS.items()}

    def rollout(self, task: str, behaviour: Behaviour, seed: int) -> Episode:
        """Run one 50-step episode of `behaviour` on `task` from ``reset(seed=seed)``.

        Args:
            task: One of `MULTIMODAL_TASKS`.
            behaviour: The behaviour policy (see the module docstring).
            seed: Seeds the env reset and the policy's noise.

        Returns:
            The recorded episode, with oracle rewards and successes of all five tasks.
        """
        act = self._policy(task, behaviour, seed)
        env = self.env
        obs, _ = env.reset(seed=seed, options={"task": task})
        with warnings.catch_warnings():
            # Meta-World's move() warns whenever a gain saturates the action; it always does.
            warnings.simplefilter("ignore")
            return record_episode(
                env, act, obs, AGENT_STEPS, task_id=MULTIMODAL_TASKS.index(task),
                reset_seed=seed, policy=behaviour.name,
                observe=(lambda o: (o["state"], o["image"])) if self.images else None)

    def close(self) -> None:
        """Free the env's renderer."""
        self.env.close()

    def _policy(self, task: str, behaviour: Behaviour, seed: int) -> Callable[[int], np.ndarray]:
        """Return ``act(t) -> (4,) float32`` for this episode (reads the env's current state)."""
        behaviour.check("multimodal", task, MULTIMODAL_TASKS, _PARAMS)
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        noise = float(behaviour.noise)
        env = self.env

        def uniform() -> np.ndarray:
            return rng.uniform(-1.0, 1.0, size=4).astype(np.float32)

        if behaviour.policy == "random":
            return lambda t: uniform()

        truncate = float(behaviour.param("truncate", 1.0))
        if not 0.0 <= truncate <= 1.0:
            raise ValueError("expert: truncate must lie in [0, 1]")
        offset = float(behaviour.param("offset", 0.0))
        if offset < 0.0:
            raise ValueError("expert: offset must be >= 0")
        direction = rng.normal(size=3)
        shift = offset * direction / np.linalg.norm(direction)
        expert = self._experts[task]
        switch = round(truncate * AGENT_STEPS)

        def scripted(t: int) -> np.ndarray:
            if t >= switch:
                return uniform()
            obs = env.expert_observation(task)
            obs[4:7] += shift
            a = expert.get_action(obs)
            if noise > 0:
                a = a + rng.normal(0.0, noise, size=4)
            return np.clip(a, -1.0, 1.0).astype(np.float32)

        return scripted
