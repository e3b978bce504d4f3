"""Measure the figures of an AntMaze dataset card: reward-1 counts, endings, coverage, goal success.

    python tools/antmaze_figures.py antmaze/medium-tiny-v1 [--root DIR] [--goal-episodes N]

Reads the generated dataset through the oracle view (`benchmark.data.load`) and prints, as
markdown for the card: per task, its episodes, transitions, terminated (reward-1) endings and the
rows whose reward for that task is 1, split by the data they sit in (the task's own share or the
other tasks'); the rows where the ant lies upside down (`benchmark.envs.antmaze.ant.upside_down`:
a fallen ant that stays fallen until its episode's end, since the maze env, like D4RL's, does not
end an episode on a fall) and the episodes with such a row; and the visited cells as a grid of
transition counts. It writes the same grid as a
heat map, ``coverage.png``, into the dataset's folder under ``datasets/``. With
``--goal-episodes N`` it also rolls N episodes of each group's first behaviour with the domain's
roller (seeds disjoint from the data's: odd) and reports the planner + ant success at reaching
behaviour goals (`benchmark.envs.antmaze.policies.Roller.goal_stats`); a behaviour with no goals
(``random``) reports none. Runs from any directory (its checkout first on ``sys.path``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from benchmark import envs, paths  # noqa: E402
from benchmark.data import get_spec, load, views  # noqa: E402
from benchmark.envs.antmaze.ant import upside_down  # noqa: E402
from benchmark.envs.antmaze.env import EPISODE_STEPS  # noqa: E402
from benchmark.envs.antmaze.maze import MAZES  # noqa: E402


def reward_counts(data) -> list[str]:
    """Markdown rows: per task, episodes, transitions, terminated endings, reward-1 rows."""
    rows = ["| task | episodes | transitions | terminated (reward 1) | truncated | reward-1 rows "
            "in its own data | reward-1 rows in other tasks' data |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for t, task in enumerate(data.tasks):
        own = data.task_ids == t
        hit = data.rewards[:, t] == 1.0
        rows.append(f"| {task} | {len(np.unique(data.episode_ids[own]))} | {int(own.sum())} | "
                    f"{int(data.terminated[own].sum())} | {int(data.truncated[own].sum())} | "
                    f"{int((hit & own).sum())} | {int((hit & ~own).sum())} |")
    return rows


def fallen(data) -> str:
    """A line: rows with the ant upside down, and episodes that have any, of the whole data."""
    down = upside_down(data.observations)
    episodes = np.unique(data.episode_ids)
    with_fall = np.unique(data.episode_ids[down])
    return (f"upside down: {int(down.sum())} of {len(down)} rows ({100 * down.mean():.1f}%), in "
            f"{len(with_fall)} of {len(episodes)} episodes")


def coverage(data, maze) -> np.ndarray:
    """Transitions per maze cell (rows x cols of the map), by the cell of the torso."""
    grid = np.zeros((maze.rows, maze.cols), np.int64)
    for xy in data.observations[:, :2]:
        row, col = maze.free_cell_of(xy)
        grid[row, col] += 1
    return grid


def grid_markdown(grid: np.ndarray, maze) -> list[str]:
    """The grid as a markdown table (``#`` for walls)."""
    out = ["| row \\ col | " + " | ".join(str(c) for c in range(maze.cols)) + " |",
           "| --- " * (maze.cols + 1) + "|"]
    for r in range(maze.rows):
        cells = ["#" if maze.layout[r][c] else str(grid[r, c]) for c in range(maze.cols)]
        out.append(f"| {r} | " + " | ".join(cells) + " |")
    return out


def heat_map(grid: np.ndarray, maze, title: str, path: Path) -> None:
    """Write the coverage grid as a PNG (walls grey, counts on a log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    walls = np.array(maze.layout, bool)
    shown = np.ma.masked_array(np.log10(grid + 1.0), mask=walls)
    fig, ax = plt.subplots(figsize=(maze.cols * 0.55 + 1.5, maze.rows * 0.55))
    ax.imshow(walls, cmap="Greys", vmin=0, vmax=2.5)
    image = ax.imshow(shown, cmap="viridis")
    for row, col in maze.goal_cells.values():
        ax.text(col, row, "G", ha="center", va="center", color="red", fontsize=9)
    ax.text(maze.start[1], maze.start[0], "S", ha="center", va="center", color="white")
    ax.set_title(title, fontsize=8)
    ax.set_xticks(range(maze.cols))
    ax.set_yticks(range(maze.rows))
    fig.colorbar(image, ax=ax, label="log10(transitions + 1)")
    fig.tight_layout()
    fig.savefig(path, dpi=80, metadata={"Software": None})
    plt.close(fig)


def goal_success(dataset_id: str, episodes: int) -> str:
    """Planner + ant success at reaching behaviour goals over `episodes` episodes per group.

    `Roller.goal_stats` counts a goal unreached both when it timed out (``goal_steps``) and when
    its episode ended first; where ``goal_steps`` is at least the episode's length (D4RL's 1000,
    this data's default) no goal can time out, so every unreached goal is one cut by its
    episode's end and says nothing about the ant: the line says so.
    """
    spec = get_spec(dataset_id)
    roller = envs.make_roller(spec.domain)
    limits = set()
    for g, group in enumerate(spec.groups):
        behaviour = group.behaviours[0].to_behaviour()
        limits.add(int(behaviour.param("goal_steps", EPISODE_STEPS)))
        for i in range(episodes):
            roller.rollout(group.task, behaviour, 2 * (10_000 * g + i) + 1)
    reached, unreached = roller.goal_stats["reached"], roller.goal_stats["unreached"]
    if reached + unreached == 0:
        return "no behaviour goals (the behaviour walks to none)"
    total = episodes * len(spec.groups)
    line = (f"{reached} of {reached + unreached} behaviour goals reached "
            f"({reached / (reached + unreached):.1%}), {reached / total:.2f} per episode, "
            f"{episodes} episodes per task")
    if min(limits) >= EPISODE_STEPS:
        line += (f"; a goal has {min(limits)} steps, no less than an episode, so none timed out: "
                 f"every goal that had its full time was reached, and the {unreached} unreached "
                 "were still being walked to when their episode ended")
    return line


def main(argv: list[str] | None = None) -> None:
    """Print the card figures and write ``coverage.png``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset_id")
    parser.add_argument("--root", type=Path, default=None, help="data cache root")
    parser.add_argument("--goal-episodes", type=int, default=0)
    args = parser.parse_args(argv)
    spec = get_spec(args.dataset_id)
    maze = MAZES[spec.domain.removeprefix("antmaze-")]
    data = load(args.dataset_id, views.oracle(), root=args.root)
    print("\n".join(reward_counts(data)) + "\n")
    print(fallen(data) + "\n")
    grid = coverage(data, maze)
    visited = int((grid > 0).sum())
    print(f"visited {visited} of {len(maze.free_cells())} free cells\n")
    print("\n".join(grid_markdown(grid, maze)) + "\n")
    heat_map(grid, maze, f"{args.dataset_id}: transitions per cell",
             paths.datasets_root() / args.dataset_id / "coverage.png")
    if args.goal_episodes:
        print(goal_success(args.dataset_id, args.goal_episodes))


if __name__ == "__main__":
    main()
