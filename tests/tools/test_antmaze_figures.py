"""tools/antmaze_figures.py: the card figures of an AntMaze dataset, from the data."""

import numpy as np
import pytest
from tool_modules import tool_module

from benchmark.data import generate, load, views
from benchmark.envs.antmaze.maze import MEDIUM

TINY = "antmaze/medium-tiny-v1"


@pytest.fixture(scope="module")
def tool():
    with tool_module("antmaze_figures") as module:
        yield module


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    generate(TINY, out=root)
    return load(TINY, views.oracle(), root=root)


def test_coverage_counts_every_transition_in_a_free_cell(tool, data, tmp_path):
    grid = tool.coverage(data, MEDIUM)
    assert grid.sum() == len(data)
    walls = np.array(MEDIUM.layout, bool)
    assert grid[walls].sum() == 0
    # the start of every episode is counted in its cell
    first = data.observations[np.r_[0, np.flatnonzero(np.diff(data.episode_ids)) + 1], :2]
    for xy in first:
        assert grid[MEDIUM.free_cell_of(xy)] > 0
    tool.heat_map(grid, MEDIUM, "test", tmp_path / "coverage.png")
    assert (tmp_path / "coverage.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_reward_counts_split_own_and_shared_rows(tool, data):
    rows = tool.reward_counts(data)
    assert len(rows) == 2 + len(data.tasks)
    for t, row in enumerate(rows[2:]):
        cells = [c.strip() for c in row.strip("|").split("|")]
        own = data.task_ids == t
        hits = data.rewards[:, t] == 1
        assert cells[0] == data.tasks[t]
        assert int(cells[3]) == int(data.terminated[own].sum())
        assert (int(cells[5]), int(cells[6])) == ((hits & own).sum(), (hits & ~own).sum())
        assert int(cells[5]) + int(cells[6]) == int(data.rewards[:, t].sum())


def test_fallen_counts_the_rows_with_the_ant_on_its_back(tool, data):
    line = tool.fallen(data)
    up = 1 - 2 * (data.observations[:, 4] ** 2 + data.observations[:, 5] ** 2)  # quaternion
    down = up < 0
    assert down.any()  # the tiny data's random ants fall
    assert line.startswith(f"upside down: {int(down.sum())} of {len(data)} rows")
    assert line.endswith(f"in {len(np.unique(data.episode_ids[down]))} of "
                         f"{len(np.unique(data.episode_ids))} episodes")
