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

Protocol numbers of the suites (`benchmark.protocol` has the rules every suite shares):
    ``paper``: data-sharing paper, Table 1 caption: 6 seeds, mean +- 95% CI. Its training
        length, checkpointing and episode count are not in the paper text, so we DECIDE 500k
        steps as for door/drawer, a checkpoint every 50k (an AntMaze evaluation is up to 1000
        steps per episode, 5x door/drawer's), the final checkpoint scored, 10 episodes per task.
        With the CQL AntMaze settings of baselines/configs/antmaze-*-paper.toml.
    ``cpu``: PROVISIONAL, not yet chosen from measured curves (issue 14 asks for that): 100k
        steps (the CQL AntMaze settings spend the first 40k on behaviour cloning), a checkpoint
        every 10k, the final 3 scored, 10 episodes per task, with
        baselines/configs/antmaze-*-cpu.toml.
    ``smoke``: 200 steps on the tiny datasets, one checkpoint, one episode per task, one seed:
        plumbing only, and cheap (an episode may last 1000 steps: the large maze's 7 tasks cost
        7,000 simulator steps per evaluation), since `make reproduce-tables` retrains it.

Datasets: ``antmaze/medium-v1`` and ``antmaze/large-v1`` (the D4RL-style data; generating them
needs the trained reacher) and the tiny ``antmaze/medium-tiny-v1`` / ``antmaze/large-tiny-v1``
(uniform random actions: plumbing fixtures, see their cards).

Importing this package is cheap (domain discovery imports every subpackage): the simulator is
imported only when an env is made.
"""

from __future__ import annotations

from benchmark.envs import Domain, TaskIndicator, register
from benchmark.envs.antmaze.maze import LARGE, MEDIUM, Maze
from benchmark.protocol import Settings, Suite

EPISODE_STEPS = 1000
"""Steps after which an episode is truncated (D4RL's AntMaze timeout; the paper's maximum)."""
STATE_DIM = 29
"""The ant's qpos (15, torso xy first) and qvel (14): the observation before the task id."""

_DATA_SHARING = "data-sharing paper, Table 1 caption (6 seeds, 95% CI); the rest decided (module)"


def _suite(maze: Maze) -> Suite:
    name = f"antmaze-{maze.name}"
    return Suite(
        name=name, domain=name, multitask=True, dataset_id=f"antmaze/{maze.name}-v1",
        success_examples_id=None,
        profiles={
            "paper": Settings(
                images=False, train_steps=500_000, checkpoint_every=50_000, scored_checkpoints=1,
                eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING),
            "cpu": Settings(
                images=False, train_steps=100_000, checkpoint_every=10_000, scored_checkpoints=3,
                eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5),
                source=_DATA_SHARING + "; steps reduced (cpu), provisional (module)"),
            "smoke": Settings(
                images=False, train_steps=200, checkpoint_every=200, scored_checkpoints=1,
                eval_episodes=1, seeds=(0,), dataset_id=f"antmaze/{maze.name}-tiny-v1",
                source="smoke (plumbing only)"),
        },
    )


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
        suites=(_suite(maze),),
    ))


MEDIUM_DOMAIN = _domain(MEDIUM, "AntMazeMediumEnv", "MediumRoller")
LARGE_DOMAIN = _domain(LARGE, "AntMazeLargeEnv", "LargeRoller")
