"""The ant's low-level goal reacher: its training env, its observation, and the trained policy.

D4RL's AntMaze data were collected by a learned goal-reaching ant policy steered by a waypoint
planner; no such policy ships with gymnasium-robotics, so we train our own (issue 14), as OGBench
trains its ant expert (SAC, 400k env steps, ``data_gen_scripts/main_sac.py``). This module holds
what the library needs of it: the env it is trained in (`AntGoalEnv`), the observation it reads
(`policy_observation`, shared by that env and the maze roller, so they cannot drift apart), and
the trained policy as a frozen network (`GoalReacher`, read from its versioned artifact
``datasets/antmaze/<name>-vN/``). The training itself composes a learner of the baselines and
lives outside the library (``tools/train_ant_reacher.py``).

The ant. Gymnasium's ``Ant-v5`` (``gymnasium.envs.mujoco.ant_v5.AntEnv``, its ``ant.xml``, frame
skip 5, dt 0.05 s, actions in [-1, 1]^8), the body gymnasium-robotics' ``AntMaze_*-v5`` puts in
its mazes, built with the settings the maze env uses: torso xy kept in the state
(``exclude_current_positions_from_observation=False``) and no contact forces
(``include_cfrc_ext_in_observation=False``), so the ant's state is D4RL's 29 numbers: qpos (15:
torso xyz, torso quaternion, 8 joint angles) and qvel (14). Unlike the maze env (reset noise 0),
training keeps Ant-v5's reset noise (0.1) for varied starts.

The task (`AntGoalEnv`). An xy goal a few metres away (distance uniform in ``goal_distance``,
direction uniform), relative to the torso; when the torso comes within ``goal_radius`` (0.5 m,
D4RL's reward radius) the goal counts as reached and a new one is drawn around the torso; a goal
not reached in ``goal_steps`` steps counts as missed and is replaced too. The episode ends when
the ant is unhealthy (``terminated``: Ant-v5's torso z outside [0.2, 1.0], or, our addition,
upside down, the torso's z axis below the horizon: a random ant often flips onto its back, where z
stays healthy but it can never walk again) or after ``episode_steps`` (``truncated``).

Observation (`policy_observation`): the 27 proprioceptive numbers (the state without torso xy)
and the goal's direction from the torso as a unit vector, 29 float32. D4RL's reacher reads the
same relative goal rescaled to norm 10 (``goal_tuple / np.linalg.norm(goal_tuple) * 10.0``),
OGBench's ant expert a unit direction (``GymXYWrapper``): both tell the policy where to go, not how
far, which is what a waypoint follower needs; we take OGBench's unit scale.

Reward: the torso's velocity towards the goal, ``dot(xy' - xy, u) / dt`` in m/s, with ``u`` the
unit direction the policy saw. It is OGBench's directional reward (``GymXYWrapper``: displacement
along the commanded direction) with the direction pointing at the goal, divided by dt to be in
Ant-v5's forward-reward units. Nothing else: no alive bonus, no control or contact cost (as
OGBench); reaching is measured, not rewarded (a bonus would teach stopping at goals, which the
data never asks for: D4RL draws the next goal on arrival).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

PROPRIO_DIM = 27
"""Ant state without torso xy: qpos[2:15] (13) and qvel (14)."""
OBS_DIM = PROPRIO_DIM + 2
"""The reacher's observation: proprioception and the goal direction."""
ACT_DIM = 8
"""Ant-v5 actions (hip and ankle torques), in [-1, 1]."""

REACHER_ID = "antmaze/ant-goal-reacher-v1"
"""The versioned goal-reacher artifact the AntMaze datasets are generated with."""
POLICY_FILE = "policy.npz"
"""The artifact's weights file (listed with its sha256 in ``manifest.json``)."""
MANIFEST_FILE = "manifest.json"


def direction(vector: np.ndarray) -> np.ndarray:
    """`vector` (..., 2) scaled to unit length (zero where it is zero)."""
    v = np.asarray(vector, dtype=np.float64)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, norm, out=np.zeros_like(v), where=norm > 1e-8)


def upside_down(state: np.ndarray) -> bool | np.ndarray:
    """Whether the torso's z axis points below the horizon: one state (bool) or each of (n, d).

    A state is qpos then qvel (a maze observation starts with one). The world z component of the
    body z axis of the torso quaternion (w, x, y, z) = qpos[3:7] is 1 - 2 (x^2 + y^2). It is the
    AntMaze domains' failure test (`benchmark.envs.Domain.failure`): an ant on its back all but
    never gets up again (antmaze/medium-v1, whose episodes went on after a fall: 3 of its 637
    episodes with a fall ended right side up, 99.4% of the rows after a first fall are upside
    down), and the reacher's training env ends there.
    """
    s = np.asarray(state, dtype=np.float64)
    x, y = s[..., 4], s[..., 5]
    down = 1.0 - 2.0 * (x * x + y * y) < 0.0
    return bool(down) if down.ndim == 0 else down


def policy_observation(state: np.ndarray, target_xy: np.ndarray) -> np.ndarray:
    """The reacher's observation: an ant state (29: qpos, qvel) and an xy target (module doc).

    Args:
        state: The ant's state, qpos (torso xy first) then qvel, (..., 29).
        target_xy: Where the ant should go (goal or waypoint), world xy, (..., 2).

    Returns:
        float32 (..., 29): ``state[..., 2:]`` then the unit direction from torso to target.
    """
    state = np.asarray(state)
    toward = direction(np.asarray(target_xy)[..., :2] - state[..., :2])
    return np.concatenate([state[..., 2:], toward], axis=-1).astype(np.float32)


@dataclass(frozen=True)
class GoalTask:
    """The goal stream of `AntGoalEnv` (module docstring, "The task"); defaults are ours."""

    goal_distance: tuple[float, float] = (2.0, 6.0)
    """(min, max) distance of a new goal from the torso, metres: a few metres, the span of the
    waypoints a planner over 4 m cells gives (the next cell's centre is 2-6 m away)."""
    goal_radius: float = 0.5
    """Distance at which a goal counts as reached (D4RL AntMaze's reward radius)."""
    goal_steps: int = 200
    """Steps (10 s) a goal may take before it counts as missed and is replaced."""
    episode_steps: int = 1000
    """Steps after which the episode is truncated (D4RL's and OGBench's 1000)."""
    reset_noise_scale: float = 0.1
    """Ant-v5's reset noise on qpos (uniform) and qvel (normal); Ant-v5's default."""

    def __post_init__(self) -> None:
        low, high = self.goal_distance
        if not 0 < low <= high or self.goal_radius <= 0 or min(self.goal_steps,
                                                               self.episode_steps) < 1:
            raise ValueError(f"invalid goal task {self}: need 0 < min distance <= max, "
                             "goal_radius > 0, goal_steps and episode_steps >= 1")


class AntGoalEnv(gym.Env):
    """Ant-v5 asked to walk to a stream of xy goals a few metres away (module docstring).

    Observations are `policy_observation` (29 float32), actions Ant-v5's. ``info``: ``success``
    (this step reached the goal), ``goals_reached``, ``goals_missed`` (so far this episode),
    ``xy`` (torso), ``goal`` (the goal now posed, after any replacement).

    Args:
        task: The goal stream and episode length.
        render_mode: None or ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, task: GoalTask = GoalTask(), render_mode: str | None = None):
        from gymnasium.envs.mujoco.ant_v5 import AntEnv

        self.task = task
        self.render_mode = render_mode
        self.ant = AntEnv(exclude_current_positions_from_observation=False,
                          include_cfrc_ext_in_observation=False,
                          reset_noise_scale=task.reset_noise_scale, render_mode=render_mode)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.action_space = self.ant.action_space
        self.goal = np.zeros(2)
        self._state = np.zeros(OBS_DIM)
        self._t = self._goal_t = self.goals_reached = self.goals_missed = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; `seed` seeds this env's generator, which seeds everything else.

        The ant's reset noise comes from a seed drawn from ``self.np_random``, and so do the goals:
        one seed decides the whole episode.
        """
        super().reset(seed=seed)
        self._state, _ = self.ant.reset(seed=int(self.np_random.integers(2**31)))
        self._t = self.goals_reached = self.goals_missed = 0
        self._new_goal()
        return policy_observation(self._state, self.goal), self._info(False)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One Ant-v5 step; reward = velocity towards the goal (m/s), goals replaced as due."""
        xy = self._state[:2].copy()
        toward = direction(self.goal - xy)
        self._state, _, terminated, _, _ = self.ant.step(action)
        terminated = terminated or upside_down(self._state)
        reward = float(np.dot(self._state[:2] - xy, toward) / self.ant.dt)
        self._t += 1
        self._goal_t += 1
        success = bool(np.linalg.norm(self.goal - self._state[:2]) <= self.task.goal_radius)
        if success:
            self.goals_reached += 1
            self._new_goal()
        elif self._goal_t >= self.task.goal_steps:
            self.goals_missed += 1
            self._new_goal()
        truncated = self._t >= self.task.episode_steps and not terminated
        obs = policy_observation(self._state, self.goal)
        return obs, reward, bool(terminated), truncated, self._info(success)

    def render(self) -> np.ndarray | None:
        """The ant's ``rgb_array`` frame (goal not drawn)."""
        return self.ant.render()

    def close(self) -> None:
        """Release the simulator."""
        self.ant.close()

    @property
    def state(self) -> np.ndarray:
        """The ant's 29-number state (qpos, qvel), a copy."""
        return self._state.copy()

    def _new_goal(self) -> None:
        angle = self.np_random.uniform(0.0, 2.0 * np.pi)
        dist = self.np_random.uniform(*self.task.goal_distance)
        self.goal = self._state[:2] + dist * np.array([np.cos(angle), np.sin(angle)])
        self._goal_t = 0

    def _info(self, success: bool) -> dict[str, Any]:
        return {"success": success, "goals_reached": self.goals_reached,
                "goals_missed": self.goals_missed, "xy": self._state[:2].copy(),
                "goal": self.goal.copy()}


class GoalReacher:
    """The trained reacher as a frozen network: ReLU MLP -> (mean, log std), action tanh(mean).

    The actor of `baselines.learners.sac.SAC` (its ``TanhGaussianActor``), evaluated in numpy so
    that the library runs it without the learner: ``layers`` are its ``(weight (out, in), bias)``
    pairs; the last layer's output is the pre-tanh mean (first ``act_dim``) and log std.

    Args:
        layers: ``(weight, bias)`` per linear layer, PyTorch's ``nn.Linear`` layout.
        log_std_range: The actor's clamp of the log std.
    """

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]],
                 log_std_range: tuple[float, float] = (-20.0, 2.0)):
        self.layers = [(np.asarray(w, np.float32), np.asarray(b, np.float32)) for w, b in layers]
        self.obs_dim = self.layers[0][0].shape[1]
        self.act_dim = self.layers[-1][0].shape[0] // 2
        self.log_std_range = log_std_range

    @classmethod
    def load(cls, folder: str | Path) -> GoalReacher:
        """The reacher of an artifact folder (``manifest.json`` + ``policy.npz``), sha256 checked.

        Raises:
            FileNotFoundError: The folder has no manifest (the policy is not trained yet).
            ValueError: The weights file does not match its manifest.
        """
        from benchmark.data.download import sha256_file

        folder = Path(folder)
        manifest_path = folder / MANIFEST_FILE
        if not manifest_path.is_file():
            raise FileNotFoundError(
                f"{manifest_path} does not exist: the goal reacher is not trained yet (train it "
                f"with `python tools/train_ant_reacher.py`, see its card)")
        manifest = json.loads(manifest_path.read_text())
        entry = next(f for f in manifest["files"] if f["path"] == POLICY_FILE)
        digest = sha256_file(folder / POLICY_FILE)
        if digest != entry["sha256"]:
            raise ValueError(f"{folder / POLICY_FILE}: sha256 {digest} is not the manifest's "
                             f"{entry['sha256']}")
        net = manifest["network"]
        return cls.from_arrays(np.load(folder / POLICY_FILE),
                               (net["log_std_min"], net["log_std_max"]))

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray],
                    log_std_range: tuple[float, float] = (-20.0, 2.0)) -> GoalReacher:
        """From the actor's state dict as arrays (``layers.<i>.weight`` / ``layers.<i>.bias``)."""
        count = len([k for k in arrays if k.endswith(".weight")])
        return cls([(arrays[f"layers.{i}.weight"], arrays[f"layers.{i}.bias"])
                    for i in range(count)], log_std_range)

    def distribution(self, observation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pre-tanh mean and clamped log std, each (..., act_dim)."""
        x = np.asarray(observation, np.float32)
        for w, b in self.layers[:-1]:
            x = np.maximum(x @ w.T + b, 0.0)
        w, b = self.layers[-1]
        out = x @ w.T + b
        mean, log_std = out[..., : self.act_dim], out[..., self.act_dim :]
        return mean, np.clip(log_std, *self.log_std_range)

    def act(self, observation: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """tanh(mean) for `observation` (..., 29); with `rng`, a sample tanh(mean + std eps)."""
        mean, log_std = self.distribution(observation)
        if rng is None:
            return np.tanh(mean)
        eps = rng.standard_normal(mean.shape).astype(np.float32)
        return np.tanh(mean + np.exp(log_std) * eps)


def load_reacher(artifact: str = REACHER_ID) -> GoalReacher:
    """The goal reacher of a versioned artifact under ``datasets/`` (default `REACHER_ID`)."""
    from benchmark import paths

    return GoalReacher.load(paths.datasets_root() / artifact)
