"""The multi-task AntMaze env: the ant in a maze, one task per goal cell, the task id observed.

The world is gymnasium-robotics' AntMaze (``AntMaze_*-v5``): its maze walls
(``gymnasium_robotics.envs.maze.maze_v4.Maze.make_maze``, 4 m cells, walls 2 m high) around
gymnasium's ``Ant-v5`` body with the settings of `benchmark.envs.antmaze.ant` (torso xy kept in the
state, no contact forces, frame skip 5). What is ours is the task layer, after the data-sharing
paper's AntMaze (Sec. 5, following CDS, Yu et al. 2021):

- Tasks: the goal cells of `benchmark.envs.antmaze.maze` (medium 3, large 7), in task-id order;
  a task's goal is the centre of its cell (``Maze.goal_xy``).
- Observation: D4RL's 29 ant numbers (qpos 15, torso xy first; qvel 14) then the one-hot task id
  (K), float32; the goal itself is not observed (the task id says which one).
- Reward: 1 when the torso is within `GOAL_RADIUS` (0.5 m, D4RL's) of the task's goal, else 0.
  ``info["successes"]`` holds every task's (the oracle the generator stores as labels).
- Endings: ``terminated`` at reward 1 (the paper: "we terminate the episode upon seeing a reward
  of 1"); ``truncated`` after `EPISODE_STEPS` (1000) steps otherwise. The ant falling or flipping
  ends nothing, as in D4RL's and gymnasium-robotics' mazes.
- Reset: ``reset(seed=s, options={"task": name, "cell": (row, col)})``. The torso starts at the
  centre of ``cell`` (default: the maze's start cell, where evaluation starts) with Ant-v5's reset
  noise (0.1: qpos uniform, qvel normal; D4RL's ant uses the same), drawn from a seed the env's
  generator draws from `s`: one seed decides the episode, as in `ant.AntGoalEnv`.

Importing this module is cheap; the simulator is imported when an env is made.
"""

from __future__ import annotations

import os
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from benchmark.envs.antmaze import EPISODE_STEPS, STATE_DIM
from benchmark.envs.antmaze.maze import MAZES, SCALE, Cell, Maze

GOAL_RADIUS = 0.5
"""Distance of the torso from a task's goal at which its reward is 1 (D4RL AntMaze)."""
RESET_NOISE = 0.1
"""Ant-v5's default reset noise (D4RL's ant: qpos + U(-0.1, 0.1), qvel + 0.1 N(0, 1))."""
WALL_HEIGHT = 0.5
"""gymnasium-robotics AntMaze ``maze_height`` (times the 4 m scale: walls 2 m high)."""


class AntMazeEnv(gym.Env):
    """The ant in one maze, with that maze's goal tasks (module docstring).

    Subclasses fix the maze (`AntMazeMediumEnv`, `AntMazeLargeEnv`); the registered gymnasium ids
    make those.

    Args:
        task: The task of the first episode (switch with ``reset(options={"task": ...})``).
        images: Must be False (AntMaze is a state-observation domain here).
        render_mode: None or ``"rgb_array"`` (for looking, not for data).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 20}
    maze_name: ClassVar[str] = ""

    def __init__(self, task: str | None = None, images: bool = False,
                 render_mode: str | None = None) -> None:
        if images:
            raise ValueError("AntMaze has no image observations")
        self.maze: Maze = MAZES[self.maze_name]
        self.tasks = self.maze.tasks
        self.task = self._task_id(task or self.tasks[0])
        self.goals = np.stack([self.maze.goal_xy(t) for t in self.tasks])
        self.render_mode = render_mode
        self.ant = _make_ant(self.maze, render_mode)
        k = len(self.tasks)
        self.observation_space = spaces.Box(-np.inf, np.inf, (STATE_DIM + k,), np.float32)
        self.action_space = self.ant.action_space
        self._state = np.zeros(STATE_DIM)
        self._t = 0

    def _task_id(self, task: str) -> int:
        if task not in self.tasks:
            raise ValueError(f"unknown antmaze-{self.maze.name} task {task!r}; expected one of "
                             f"{self.tasks}")
        return self.tasks.index(task)

    # ------------------------------------------------------------------------------ gym API

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start at the centre of ``options["cell"]`` (default the maze's start), with noise."""
        super().reset(seed=seed)
        options = options or {}
        if "task" in options:
            self.task = self._task_id(options["task"])
        cell: Cell = tuple(options.get("cell", self.maze.start))  # type: ignore[assignment]
        if not self.maze.is_free(cell):
            raise ValueError(f"reset cell {cell} is not a free cell of the {self.maze.name} maze")
        self.ant.init_qpos[:2] = self.maze.cell_center(cell)
        self._state, _ = self.ant.reset(seed=int(self.np_random.integers(2**31)))
        self._t = 0
        return self._observation(), {"xy": self._state[:2].copy()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One Ant-v5 step; reward 1 (and the end) within `GOAL_RADIUS` of the task's goal."""
        self._state, _, _, _, _ = self.ant.step(np.asarray(action, dtype=np.float64))
        self._t += 1
        successes = self.successes()
        success = bool(successes[self.task])
        truncated = self._t >= EPISODE_STEPS and not success
        info = {"success": success, "successes": successes, "xy": self._state[:2].copy()}
        return self._observation(), float(success), success, truncated, info

    def render(self) -> np.ndarray | None:
        """The ant's ``rgb_array`` frame."""
        return self.ant.render()

    def close(self) -> None:
        """Release the simulator."""
        self.ant.close()

    # ------------------------------------------------------------------------------ state

    def successes(self) -> np.ndarray:
        """(K,) bool: whether the torso is within `GOAL_RADIUS` of each task's goal."""
        return np.linalg.norm(self.goals - self._state[:2], axis=1) <= GOAL_RADIUS

    @property
    def state(self) -> np.ndarray:
        """The ant's 29-number state (qpos, qvel), float64, a copy (for behaviour policies)."""
        return self._state.copy()

    @property
    def model(self) -> Any:
        """The MuJoCo model."""
        return self.ant.model

    @property
    def data(self) -> Any:
        """The MuJoCo data (`benchmark.envs.sim.StabilityGuard` watches it)."""
        return self.ant.data

    def _observation(self) -> np.ndarray:
        onehot = np.zeros(len(self.tasks))
        onehot[self.task] = 1.0
        return np.concatenate([self._state, onehot]).astype(np.float32)


class AntMazeMediumEnv(AntMazeEnv):
    """The medium maze (gymnasium-robotics ``MEDIUM_MAZE``, D4RL ``BIG_MAZE``), 3 tasks."""

    maze_name = "medium"


class AntMazeLargeEnv(AntMazeEnv):
    """The large maze (gymnasium-robotics ``LARGE_MAZE``, D4RL ``HARDEST_MAZE``), 7 tasks."""

    maze_name = "large"


def _make_ant(maze: Maze, render_mode: str | None) -> Any:
    """Ant-v5 inside `maze`'s walls, built as gymnasium-robotics' ``AntMazeEnv`` builds it."""
    from gymnasium.envs.mujoco import ant_v5
    from gymnasium_robotics.envs.maze.maze_v4 import Maze as RoboticsMaze

    ant_xml = os.path.join(os.path.dirname(ant_v5.__file__), "assets", "ant.xml")
    _, xml_path = RoboticsMaze.make_maze(ant_xml, [list(r) for r in maze.layout], SCALE,
                                         WALL_HEIGHT)
    try:
        return ant_v5.AntEnv(xml_file=xml_path, exclude_current_positions_from_observation=False,
                             include_cfrc_ext_in_observation=False,
                             terminate_when_unhealthy=False, reset_noise_scale=RESET_NOISE,
                             render_mode=render_mode)
    finally:  # the model is compiled; the temporary file make_maze wrote is not needed again
        os.unlink(xml_path)
