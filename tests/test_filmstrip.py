"""The filmstrip of a trained policy: THE evaluation, filmed, and matching the run's result."""

import json
import shutil

import cv2
import numpy as np
import pytest

from benchmark import protocol
from benchmark.data import get
from benchmark.evaluate import EpisodeOutcome
from benchmark.filmstrip import CELL, FilmstripError, best_and_worst, film, filmstrip, pick_frames
from benchmark.runner import execute, plan
from benchmark.runner.loop import final_agent_path
from benchmark.runner.plan import share_training


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """CEBORL (per task) and BC (one training per seed) at the multimodal smoke profile."""
    root = tmp_path_factory.mktemp("filmstrip")
    runs = share_training(plan("smoke", ["multimodal"], ["ceborl", "bc"], seeds=[0],
                               tasks=["door-open"]))
    execute(runs, workers=1, results_root=root / "results", work_root=root / "runs",
            show_progress=False, threads=1)
    return root, runs


def test_a_finished_run_keeps_its_final_agent(trained):
    root, runs = trained
    for spec in runs:
        assert final_agent_path(spec, root / "runs").is_file()
        assert not spec.result_path(root / "runs").with_suffix(".pt").exists()  # resume file gone


def test_filmstrip_films_the_recorded_episodes(trained):
    root, _ = trained
    filmed = film("smoke", "multimodal", "ceborl", 0, ["door-open"], root / "results",
                  root / "runs")
    episodes = filmed["door-open"]
    assert [e.outcome.reset_seed for e in episodes] == list(
        protocol.get("multimodal", "smoke").eval_seeds)
    for e in episodes:
        assert len(e.frames) == e.outcome.length + 1  # after the reset, then after each step
        assert e.frames[0].shape == (64, 64, 3) and e.frames[0].dtype == np.uint8
        assert not np.array_equal(e.frames[0], e.frames[-1])  # really rendered: the arm moved
    png = filmstrip("smoke", "multimodal", "bc", 0, root / "bc.png", ["door-open"], frames=5,
                    results_root=root / "results", work_root=root / "runs")
    image = cv2.imread(str(png))
    assert image.shape[0] == 36 + 2 * (CELL + 2) and image.shape[1] >= 5 * CELL


def test_filmstrip_refuses_what_it_cannot_show(trained, tmp_path):
    root, runs = trained
    with pytest.raises(FilmstripError, match="no result"):
        film("smoke", "multimodal", "ceborl", 1, ["door-open"], root / "results", root / "runs")
    with pytest.raises(FilmstripError, match="no final agent"):
        film("smoke", "multimodal", "ceborl", 0, ["door-open"], root / "results", tmp_path)
    # Rollouts that differ from the evaluation the result records give no picture (here the
    # record is altered: a smoke policy fails every episode, whatever its weights).
    (spec,) = [r for r in runs if r.method == "ceborl"]
    results = tmp_path / "results"
    shutil.copytree(root / "results", results)
    path = spec.result_path(results)
    raw = json.loads(path.read_text())
    episode = raw["checkpoints"][-1]["evals"][0]["episodes"][0]
    episode.update(success=not episode["success"],
                   first_success=None if episode["success"] else 3)
    path.write_text(json.dumps(raw))
    with pytest.raises(FilmstripError, match="differ from the final evaluation"):
        film("smoke", "multimodal", "ceborl", 0, ["door-open"], results, root / "runs")


def test_a_multitask_runs_one_agent_films_each_of_its_tasks(tmp_path):
    (spec,) = plan("smoke", ["doordrawer"], ["no-sharing"], seeds=[0])
    get(protocol.get("doordrawer", "smoke").dataset_id)
    execute([spec], workers=1, results_root=tmp_path / "results", work_root=tmp_path / "runs",
            show_progress=False, threads=1)
    filmed = film("smoke", "doordrawer", "no-sharing", 0, ["door-close", "drawer-open"],
                  tmp_path / "results", tmp_path / "runs")
    assert list(filmed) == ["door-close", "drawer-open"]  # the asked order, from one agent
    for episodes in filmed.values():
        assert all(len(e.frames) == e.outcome.length + 1 for e in episodes)


def test_best_and_worst_and_frame_choice():
    o = [EpisodeOutcome(1, False, 50, None), EpisodeOutcome(2, True, 50, 30),
         EpisodeOutcome(3, True, 50, 7), EpisodeOutcome(4, False, 50, None)]
    assert best_and_worst(o) == (o[2], o[3])
    assert best_and_worst(o[1:3]) == (o[2], o[1])  # no failure: the slowest success
    assert pick_frames(51, 5, None) == [0, 12, 25, 38, 50]
    assert 8 in pick_frames(51, 5, 8) and len(pick_frames(51, 5, 8)) == 5

