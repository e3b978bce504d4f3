"""A guard that turns a MuJoCo instability into the end of a failed episode.

When MuJoCo meets a non-finite or huge position, velocity or acceleration it prints a warning
and, by default, resets `mjData` to the model's initial state and carries on (``mjDSBL_AUTORESET``
off). For a benchmark that is a trap: the reset puts every object back where the model defines
it - a closed drawer, a closed door - so an unstable episode of drawer-close would "succeed" the
step after it blew up (measured on `DoorDrawerEnv`: ``qvel = 1e30`` at step 5, and the next step
reported success at simulator time 0.0125 s).

`StabilityGuard` wraps an env whose ``unwrapped.data`` is an `mujoco.MjData`: a step during which
MuJoCo counted an instability warning, or after which the state is not finite, reports
``info["unstable"] = True`` and no success for any task, and is truncated (the episode ends).
`benchmark.evaluate.make_env` puts every evaluation env behind it, and `benchmark.evaluate`
scores such an episode as a failure. Data generation does not use it yet: the check belongs in
the generator's own code, whose source hash is part of every shard, so it lands with the next
dataset versions rather than changing the bytes of the current ones.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

#: The warnings MuJoCo raises (and auto-resets on) for a diverged simulation.
INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def instability_count(data: mujoco.MjData) -> int:
    """How many instability warnings `data` has counted so far."""
    return sum(int(data.warning[w].number) for w in INSTABILITY_WARNINGS)


class StabilityGuard(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Ends an episode, with no success, at the first step where the simulation went unstable.

    It records its (empty) constructor arguments, so an env spec that names it (``env.spec``
    of a guarded env, as a Minari export stores) can be made again with ``gym.make(spec)``.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step the env; mark the step ``unstable`` (no success, truncated) if MuJoCo diverged."""
        data = getattr(self.env.unwrapped, "data", None)
        if not isinstance(data, mujoco.MjData):
            return self.env.step(action)
        before = instability_count(data)
        obs, reward, terminated, truncated, info = self.env.step(action)
        if instability_count(data) == before and np.isfinite(data.qpos).all() and np.isfinite(
                data.qvel).all():
            return obs, reward, terminated, truncated, info
        info = dict(info, success=False, unstable=True)
        if "successes" in info:
            info["successes"] = np.zeros_like(info["successes"])
        return obs, 0.0, terminated, True, info


def guard(env: gym.Env) -> gym.Env:
    """`env` behind a `StabilityGuard`."""
    return StabilityGuard(env)
