"""AntMaze maps, coordinates, goal tasks, BFS and the waypoint planner, against their sources."""

import itertools

import numpy as np
import pytest
from gymnasium_robotics.envs.maze import maps
from gymnasium_robotics.envs.maze.maze_v4 import Maze as RoboticsMaze
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import shortest_path

from benchmark.envs.antmaze.maze import LARGE, MAZES, MEDIUM, SCALE, Maze, WaypointPlanner

# Each maze beside gymnasium-robotics' plain map and its map with the D4RL start (r) and goals (g).
SOURCES = {"medium": (maps.MEDIUM_MAZE, maps.MEDIUM_MAZE_DIVERSE_G),
           "large": (maps.LARGE_MAZE, maps.LARGE_MAZE_DIVERSE_G)}


def _cells(layout, marker):
    return {(r, c) for r, row in enumerate(layout) for c, v in enumerate(row) if v == marker}


@pytest.mark.parametrize("name", MAZES)
def test_maps_are_gymnasium_robotics(name):
    plain, marked = SOURCES[name]
    maze = MAZES[name]
    assert [list(row) for row in maze.layout] == plain
    assert _cells(marked, maps.GOAL) == set(maze.goal_cells.values())
    assert _cells(marked, maps.RESET) == {maze.start}


def test_tasks_are_the_d4rl_goals_in_order():
    assert MEDIUM.tasks == ("goal-20-4", "goal-0-16", "goal-16-20")
    assert LARGE.tasks == ("goal-20-0", "goal-16-8", "goal-36-8", "goal-4-16", "goal-12-24",
                           "goal-20-24", "goal-32-24")
    assert MEDIUM.goal_cells["goal-20-4"] == (2, 6)  # x = 4 col - 4, y = 4 row - 4
    with pytest.raises(ValueError, match="cell centre"):
        MEDIUM.cell_of_d4rl((2.0, 4.0))


@pytest.mark.parametrize("name", MAZES)
def test_cell_coordinates_are_the_simulators(name):
    maze = MAZES[name]
    robotics = RoboticsMaze(SOURCES[name][0], maze_size_scaling=SCALE, maze_height=0.5)
    rng = np.random.default_rng(0)
    for cell in itertools.product(range(maze.rows), range(maze.cols)):
        center = maze.cell_center(cell)
        np.testing.assert_allclose(center, robotics.cell_rowcol_to_xy(np.array(cell)))
        point = center + rng.uniform(-0.49, 0.49, 2) * SCALE
        assert maze.cell_of(point) == tuple(robotics.cell_xy_to_rowcol(point)) == cell


@pytest.mark.parametrize("name", MAZES)
def test_d4rl_coordinates(name):
    maze = MAZES[name]
    np.testing.assert_allclose(maze.to_d4rl(maze.cell_center(maze.start)), [0.0, 0.0])
    for row, col in maze.free_cells():
        d4rl = maze.to_d4rl(maze.cell_center((row, col)))
        np.testing.assert_allclose(d4rl, [4 * col - 4, 4 * row - 4])
        np.testing.assert_allclose(maze.from_d4rl(d4rl), maze.cell_center((row, col)))
    for task, cell in maze.goal_cells.items():
        x, y = (float(v) for v in task.split("-")[1:])
        np.testing.assert_allclose(maze.goal_xy(task), maze.from_d4rl((x, y)))
        assert maze.cell_of(maze.goal_xy(task)) == cell


def _scipy_distances(maze):
    cells = maze.free_cells()
    index = {c: i for i, c in enumerate(cells)}
    graph = lil_matrix((len(cells), len(cells)))
    for (r, c), i in index.items():
        for n in ((r + 1, c), (r, c + 1)):
            if n in index:
                graph[i, index[n]] = graph[index[n], i] = 1
    return cells, index, shortest_path(graph.tocsr(), unweighted=True, directed=False)


@pytest.mark.parametrize("name", MAZES)
def test_bfs_distances_and_paths_are_shortest(name):
    maze = MAZES[name]
    cells, index, dist = _scipy_distances(maze)
    for goal in cells:
        ours = maze.distances_to(goal)
        assert set(ours) == set(cells)  # both mazes are connected
        for cell in cells:
            assert ours[cell] == dist[index[cell], index[goal]]
    for start, goal in itertools.product(cells, maze.goal_cells.values()):
        path = maze.shortest_path(start, goal)
        assert path[0] == start and path[-1] == goal
        assert len(path) - 1 == dist[index[start], index[goal]]
        for a, b in itertools.pairwise(path):
            assert maze.is_free(b) and abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1


def test_a_hand_checked_path():
    # medium, start -> goal (16, 20): around the wall block in the middle, 11 moves.
    assert MEDIUM.shortest_path((1, 1), (6, 5)) == [
        (1, 1), (1, 2), (2, 2), (3, 2), (3, 3), (3, 4), (4, 4), (4, 5), (4, 6), (5, 6), (6, 6),
        (6, 5)]


def test_unreachable_and_wall_goals():
    island = Maze("island", ((1, 1, 1, 1, 1), (1, 0, 1, 0, 1), (1, 1, 1, 1, 1)), start=(1, 1),
                  goals_d4rl=((8, 0),))
    with pytest.raises(ValueError, match="no path"):
        island.next_cell((1, 1), (1, 3))
    with pytest.raises(ValueError, match="not a free cell"):
        island.distances_to((0, 0))
    with pytest.raises(ValueError, match="not a free cell"):
        Maze("bad", island.layout, start=(0, 0), goals_d4rl=())


@pytest.mark.parametrize("name", MAZES)
def test_following_the_waypoints_reaches_every_goal_by_a_shortest_path(name):
    maze = MAZES[name]
    planner = WaypointPlanner(maze)
    rng = np.random.default_rng(1)
    for start, task in itertools.product(maze.free_cells(), maze.tasks):
        goal = maze.goal_xy(task) + rng.uniform(-1, 1, 2)  # anywhere in the goal's cell
        xy = maze.cell_center(start) + rng.uniform(-1.9, 1.9, 2)
        hops = 0
        while maze.cell_of(xy) != maze.goal_cells[task]:
            nxt = planner.waypoint(xy, goal)
            assert abs(np.subtract(maze.cell_of(nxt), maze.cell_of(xy))).sum() == 1
            xy, hops = nxt, hops + 1
        assert hops == maze.distances_to(maze.goal_cells[task])[start]
        np.testing.assert_allclose(planner.waypoint(xy, goal), goal)  # in its cell: the goal


def test_a_point_in_a_wall_belongs_to_the_nearest_free_cell():
    # (1, 3) is a wall of medium; a point just inside its left edge is nearest to (1, 2).
    wall = MEDIUM.cell_center((1, 3)) + np.array([-1.9, 0.0])
    assert not MEDIUM.is_free(MEDIUM.cell_of(wall))
    assert MEDIUM.free_cell_of(wall) == (1, 2)
    assert MEDIUM.free_cell_of(np.array([100.0, 100.0])) in MEDIUM.free_cells()
