"""The AntMaze mazes: maps, cell <-> xy in two conventions, goal tasks, BFS, the waypoint planner.

Maps. ``MEDIUM`` and ``LARGE`` are gymnasium-robotics' ``MEDIUM_MAZE`` and ``LARGE_MAZE``
(``gymnasium_robotics/envs/maze/maps.py``, 1.4.2; tests/envs/test_antmaze_maze.py checks they
still are), which are D4RL's ``BIG_MAZE`` and ``HARDEST_MAZE`` (``d4rl/locomotion/maze_env.py``)
without their start/goal markers. ``layout[row][col]`` is 1 for a wall, 0 for a free cell; row 0
is the top line as printed. A cell is 4 x 4 m (``maze_size_scaling = 4`` in both).

Coordinates. We use gymnasium-robotics' world frame, the frame of the simulator we run
(``Maze.cell_rowcol_to_xy``): the map is centred on the origin, x grows with the column and y
DEcreases with the row,

    x = (col + 0.5) * 4 - cols * 2,        y = rows * 2 - (row + 0.5) * 4.

D4RL places the same cells at ``(x, y) = (4 col - 4, 4 row - 4)``: its origin is the centre of the
start cell (1, 1) (``_rowcol_to_xy`` minus the torso's start), and its y GROWS with the row.
Between the two frames, for a maze of ``rows x cols`` cells,

    x_ours = x_d4rl + 6 - 2 cols,          y_ours = 2 rows - 6 - y_d4rl,

(medium 8 x 8: ``(x - 10, 10 - y)``; large 9 x 12: ``(x - 18, 12 - y)``): a shift and a mirror in
y. The mirror does not change the task: the maze is the same graph of cells, walked by an ant
whose body is symmetric. Cells are the unit we name things by; `Maze.from_d4rl` and
`Maze.to_d4rl` convert.

Tasks. One task per goal cell of the D4RL "diverse" AntMaze data as the data-sharing paper and CDS
(Yu et al. 2021) divide it: medium 3 goals, large 7, given in D4RL's coordinates. These are the
goal cells (``G``) of gymnasium-robotics' ``MEDIUM_MAZE_DIVERSE_G`` / ``LARGE_MAZE_DIVERSE_G``
(the test checks it); that they are CDS's task goals is our reading of CDS, which gives the goal
count but not the cells. A task is named by its D4RL goal, ``goal-20-4`` for (20, 4).

Planner. `WaypointPlanner` is D4RL's navigation controller (``create_navigation_policy`` and
``_get_best_next_rowcol`` in ``maze_env.py``): the ant's cell and the goal's cell; in the goal's
cell the waypoint is the goal itself, elsewhere it is the centre of the next cell on a shortest
4-connected path of free cells (breadth-first search from the goal). Deviations: ties between
equally short paths are broken by a fixed neighbour order (left, right, down, up in the map: the
order D4RL lists them in; its own tie-break follows its search's visiting order, so where two
paths are equally short its choice can differ from ours); and D4RL finds a point's cell as
``int(1 + xy / 4)``, which puts cell borders through cell centres (half a cell off), where we use
the cell that contains the point.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType

import numpy as np

Cell = tuple[int, int]
"""A maze cell as ``(row, col)`` of the map."""

SCALE = 4.0
"""Side of a cell in metres (gymnasium-robotics ``maze_size_scaling`` for AntMaze; D4RL's 4)."""

# gymnasium_robotics.envs.maze.maps.MEDIUM_MAZE (= D4RL BIG_MAZE, markers removed).
MEDIUM_LAYOUT = (
    (1, 1, 1, 1, 1, 1, 1, 1),
    (1, 0, 0, 1, 1, 0, 0, 1),
    (1, 0, 0, 1, 0, 0, 0, 1),
    (1, 1, 0, 0, 0, 1, 1, 1),
    (1, 0, 0, 1, 0, 0, 0, 1),
    (1, 0, 1, 0, 0, 1, 0, 1),
    (1, 0, 0, 0, 1, 0, 0, 1),
    (1, 1, 1, 1, 1, 1, 1, 1),
)

# gymnasium_robotics.envs.maze.maps.LARGE_MAZE (= D4RL HARDEST_MAZE, markers removed).
LARGE_LAYOUT = (
    (1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1),
    (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1),
    (1, 0, 1, 1, 0, 1, 0, 1, 0, 1, 0, 1),
    (1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1),
    (1, 0, 1, 1, 1, 1, 0, 1, 1, 1, 0, 1),
    (1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 0, 1),
    (1, 1, 0, 1, 0, 1, 0, 1, 0, 1, 1, 1),
    (1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1),
    (1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1),
)

# The task goals in D4RL coordinates (module docstring, "Tasks"), in task-id order.
MEDIUM_GOALS_D4RL = ((20, 4), (0, 16), (16, 20))
LARGE_GOALS_D4RL = ((20, 0), (16, 8), (36, 8), (4, 16), (12, 24), (20, 24), (32, 24))

# Tie-break order of equally short paths, (drow, dcol): left, right, down, up (D4RL lists them so).
_NEIGHBOURS = ((0, -1), (0, 1), (1, 0), (-1, 0))


def task_name(d4rl_xy: tuple[float, float]) -> str:
    """The task name of a goal given in D4RL coordinates: ``goal-<x>-<y>``."""
    x, y = d4rl_xy
    return f"goal-{x:g}-{y:g}"


@dataclass(frozen=True)
class Maze:
    """One maze: its map, the start cell, the task goal cells, and geometry on them.

    Attributes:
        name: ``medium`` or ``large``.
        layout: ``layout[row][col]``, 1 wall, 0 free.
        start: The start cell (D4RL's ``r``, its origin; gymnasium-robotics' reset cell of the
            ``_DIVERSE_G`` maps).
        goals_d4rl: The task goals in D4RL coordinates, in task-id order.
    """

    name: str
    layout: tuple[tuple[int, ...], ...]
    start: Cell
    goals_d4rl: tuple[tuple[float, float], ...]
    _distances: dict[Cell, Mapping[Cell, int]] = field(
        default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len({len(r) for r in self.layout}) != 1:
            raise ValueError(f"maze {self.name!r}: rows of different lengths")
        for cell in (self.start, *self.goal_cells.values()):
            if not self.is_free(cell):
                raise ValueError(f"maze {self.name!r}: {cell} is not a free cell")

    # ---------------------------------------------------------------------------- the map

    @property
    def rows(self) -> int:
        """Number of map rows (walls included)."""
        return len(self.layout)

    @property
    def cols(self) -> int:
        """Number of map columns (walls included)."""
        return len(self.layout[0])

    def is_free(self, cell: Cell) -> bool:
        """Whether `cell` is inside the map and not a wall."""
        row, col = cell
        return 0 <= row < self.rows and 0 <= col < self.cols and self.layout[row][col] == 0

    def free_cells(self) -> tuple[Cell, ...]:
        """Every free cell, row by row."""
        return tuple((r, c) for r in range(self.rows) for c in range(self.cols)
                     if self.layout[r][c] == 0)

    @cached_property
    def goal_cells(self) -> Mapping[str, Cell]:
        """Task name -> goal cell, in task-id order."""
        return MappingProxyType({task_name(g): self.cell_of_d4rl(g) for g in self.goals_d4rl})

    @property
    def tasks(self) -> tuple[str, ...]:
        """Task names in task-id order."""
        return tuple(self.goal_cells)

    def goal_xy(self, task: str) -> np.ndarray:
        """The goal of `task` in our coordinates (the centre of its cell)."""
        return self.cell_center(self.goal_cells[task])

    # ---------------------------------------------------------------------------- coordinates

    def cell_center(self, cell: Cell) -> np.ndarray:
        """The centre of `cell` in our (gymnasium-robotics') world frame, metres."""
        row, col = cell
        return np.array([(col + 0.5) * SCALE - self.cols * SCALE / 2,
                         self.rows * SCALE / 2 - (row + 0.5) * SCALE])

    def cell_of(self, xy: np.ndarray) -> Cell:
        """The map cell containing the point `xy` (our frame); may be a wall or off the map."""
        x, y = float(xy[0]), float(xy[1])
        row = int(np.floor((self.rows * SCALE / 2 - y) / SCALE))
        col = int(np.floor((x + self.cols * SCALE / 2) / SCALE))
        return row, col

    def free_cell_of(self, xy: np.ndarray) -> Cell:
        """The free cell containing `xy`, else the free cell whose centre is nearest to it.

        A torso pressed against a wall sits in a free cell, but a point on a border, or pushed
        off by the physics, may not: it belongs to the nearest free cell.
        """
        cell = self.cell_of(xy)
        if self.is_free(cell):
            return cell
        point = np.asarray(xy, dtype=float)[:2]
        return min(self.free_cells(),
                   key=lambda c: float(np.sum((self.cell_center(c) - point) ** 2)))

    def to_d4rl(self, xy: np.ndarray) -> np.ndarray:
        """A point of our frame in D4RL's coordinates (module docstring)."""
        x, y = float(xy[0]), float(xy[1])
        return np.array([x - 1.5 * SCALE + self.cols * SCALE / 2,
                         self.rows * SCALE / 2 - 1.5 * SCALE - y])

    def from_d4rl(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray:
        """A point in D4RL's coordinates in our frame (the inverse of `to_d4rl`)."""
        x, y = float(xy[0]), float(xy[1])
        return np.array([x + 1.5 * SCALE - self.cols * SCALE / 2,
                         self.rows * SCALE / 2 - 1.5 * SCALE - y])

    def cell_of_d4rl(self, xy: tuple[float, float]) -> Cell:
        """The cell whose centre D4RL places at `xy` (``(4 col - 4, 4 row - 4)``).

        Raises:
            ValueError: `xy` is no cell centre of D4RL's grid.
        """
        col, row = xy[0] / SCALE + 1, xy[1] / SCALE + 1
        if col != int(col) or row != int(row):
            raise ValueError(f"{xy} is not a D4RL cell centre (multiples of {SCALE:g})")
        return int(row), int(col)

    # ---------------------------------------------------------------------------- search

    def distances_to(self, goal: Cell) -> Mapping[Cell, int]:
        """Steps from every free cell to `goal` along 4-connected free cells (BFS; cached).

        Cells that cannot reach `goal` are absent.
        """
        if goal not in self._distances:
            if not self.is_free(goal):
                raise ValueError(f"maze {self.name!r}: goal {goal} is not a free cell")
            dist = {goal: 0}
            frontier = deque([goal])
            while frontier:
                cell = frontier.popleft()
                for nxt in self._free_neighbours(cell):
                    if nxt not in dist:
                        dist[nxt] = dist[cell] + 1
                        frontier.append(nxt)
            self._distances[goal] = MappingProxyType(dist)
        return self._distances[goal]

    def next_cell(self, cell: Cell, goal: Cell) -> Cell:
        """The first cell after `cell` on a shortest path to `goal` (`goal` if already there).

        Raises:
            ValueError: `goal` cannot be reached from `cell`.
        """
        dist = self.distances_to(goal)
        if cell not in dist:
            raise ValueError(f"maze {self.name!r}: no path from {cell} to {goal}")
        if cell == goal:
            return goal
        return next(n for n in self._free_neighbours(cell) if dist.get(n) == dist[cell] - 1)

    def shortest_path(self, start: Cell, goal: Cell) -> list[Cell]:
        """The cells of a shortest path from `start` to `goal`, both included."""
        path = [start]
        while path[-1] != goal:
            path.append(self.next_cell(path[-1], goal))
        return path

    def _free_neighbours(self, cell: Cell) -> Iterator[Cell]:
        row, col = cell
        for dr, dc in _NEIGHBOURS:
            if self.is_free((row + dr, col + dc)):
                yield row + dr, col + dc


class WaypointPlanner:
    """D4RL's waypoint controller: the next point the ant should walk to (module docstring).

    Args:
        maze: The maze planned in.
    """

    def __init__(self, maze: Maze):
        self.maze = maze

    def waypoint(self, xy: np.ndarray, goal_xy: np.ndarray) -> np.ndarray:
        """The waypoint (our frame) for an ant at `xy` going to `goal_xy`.

        In the goal's cell the waypoint is the goal; elsewhere the centre of the next cell on a
        shortest path to the goal's cell.
        """
        here = self.maze.free_cell_of(xy)
        there = self.maze.free_cell_of(goal_xy)
        if here == there:
            return np.array(goal_xy[:2], dtype=float)
        return self.maze.cell_center(self.maze.next_cell(here, there))


MEDIUM = Maze("medium", MEDIUM_LAYOUT, start=(1, 1), goals_d4rl=MEDIUM_GOALS_D4RL)
LARGE = Maze("large", LARGE_LAYOUT, start=(1, 1), goals_d4rl=LARGE_GOALS_D4RL)
MAZES: Mapping[str, Maze] = MappingProxyType({m.name: m for m in (MEDIUM, LARGE)})
"""The mazes by name."""
