"""AntMaze (issue 14): D4RL-style diverse data in gymnasium-robotics' medium and large mazes.

Two domains from one folder, one per maze, since a domain has one task tuple: ``antmaze-medium``
(3 tasks) and ``antmaze-large`` (7 tasks), each with its suite of the same name, the data-sharing
paper's AntMaze rows (Table 1, Tables 3-4; Sec. 5 following CDS, Yu et al. 2021): one
task-conditioned agent per seed, the task's one-hot in the observation, reward 1 within 0.5 m of
the task's goal, the episode terminated there, truncated at 1000 steps, evaluation from the maze's
start cell. The pieces:

- ``maze.py``: the maps, cell <-> xy in gymnasium-robotics' frame and D4RL's, the goal cells as
  task names, breadth-first search and D4RL's waypoint planner;
- ``ant.py``: the goal-reaching ant env the low-level policy is trained in, the observation it
  reads, and the trained policy (`GoalReacher`) read from its versioned artifact
  ``datasets/antmaze/ant-goal-reacher-v1/`` (trained by ``tools/train_ant_reacher.py``);
- ``env.py``: the multi-task maze env (tasks, observation, reward, endings, reset);
- ``policies.py``: the roller, planner + reacher with D4RL's goal resampling and action noise.

The suites and their protocol numbers are in ``suites.py``.

Datasets: ``antmaze/medium-v2`` and ``antmaze/large-v2`` (the D4RL-style data the suites read;
generating them needs the trained reacher; each episode truncated where the ant lands on its
back), ``antmaze/medium-v1`` and ``antmaze/large-v1`` (the same without that truncation: 41% and
40% of their rows are a fallen ant; docs/diagnostics/antmaze.md) and the tiny
``antmaze/medium-tiny-v1`` / ``antmaze/large-tiny-v1`` (uniform random actions: plumbing
fixtures, see their cards).

An ant on its back is the domains' failure state (``Domain.failure``: `ant.upside_down`): the v2
episodes end in one, and learners value that last transition as entering an absorbing state of
reward 0 rather than bootstrapping from a state no row of the data starts from.

Importing this package is cheap (domain discovery imports every subpackage): the simulator is
imported only when an env is made.
"""

from __future__ import annotations

from benchmark.envs import Domain, TaskIndicator, register
from benchmark.envs.antmaze.maze import LARGE, MEDIUM, Maze
from benchmark.envs.antmaze.suites import suite

EPISODE_STEPS = 1000
"""Steps after which an episode is truncated (D4RL's AntMaze timeout; the paper's maximum)."""
STATE_DIM = 29
"""The ant's qpos (15, torso xy first) and qvel (14): the observation before the task id."""

def _domain(maze: Maze, env_class: str, roller: str) -> Domain:
    name = f"antmaze-{maze.name}"
    return register(Domain(
        name=name,
        tasks=maze.tasks,
        env_id=f"Rewardless/AntMaze-{maze.name.capitalize()}-v1",
        env_entry_point=f"benchmark.envs.antmaze.env:{env_class}",
        episode_steps=EPISODE_STEPS,
        # 29 ant numbers (qpos with the torso xy, qvel), then the one-hot task id.
        task_indicator=TaskIndicator(offset=STATE_DIM, num_tasks=len(maze.tasks)),
        roller=f"benchmark.envs.antmaze.policies:{roller}",
        images=False,
        suites=(suite(maze),),
        failure="benchmark.envs.antmaze.ant:upside_down",
    ))


MEDIUM_DOMAIN = _domain(MEDIUM, "AntMazeMediumEnv", "MediumRoller")
LARGE_DOMAIN = _domain(LARGE, "AntMazeLargeEnv", "LargeRoller")
