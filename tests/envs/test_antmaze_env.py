"""The multi-task AntMaze env: tasks, observation, reward radius, endings, reset, seeding."""

import gymnasium as gym
import numpy as np
import pytest

from benchmark import envs, protocol
from benchmark.envs.antmaze.env import GOAL_RADIUS, AntMazeLargeEnv, AntMazeMediumEnv
from benchmark.envs.antmaze.maze import LARGE, MEDIUM
from benchmark.evaluate import make_env


@pytest.fixture(scope="module")
def medium():
    env = AntMazeMediumEnv()
    yield env
    env.close()


def _rollout(env, seed, task, steps=40):
    obs, _ = env.reset(seed=seed, options={"task": task})
    actions = np.random.default_rng(5).uniform(-1, 1, (steps, 8))
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        out += [obs, [reward, terminated, truncated]]
    return np.concatenate([np.ravel(x) for x in out])


def test_the_two_domains_are_registered_with_their_mazes_tasks():
    assert envs.get("antmaze-medium").tasks == MEDIUM.tasks == ("goal-20-4", "goal-0-16",
                                                                 "goal-16-20")
    assert envs.get("antmaze-large").tasks == LARGE.tasks and len(LARGE.tasks) == 7
    assert {"antmaze-medium", "antmaze-large"} <= set(protocol.suites())
    env = gym.make(envs.get("antmaze-large").env_id, task="goal-32-24", images=False)
    assert isinstance(env.unwrapped, AntMazeLargeEnv)
    assert env.observation_space.shape == (29 + 7,)
    env.close()


def test_same_seed_same_bytes_and_the_seed_matters(medium):
    first = _rollout(medium, 3, "goal-0-16")
    _rollout(medium, 4, "goal-20-4")  # another episode in between: nothing carries over
    assert np.array_equal(first, _rollout(medium, 3, "goal-0-16"))
    assert np.array_equal(first, _rollout(AntMazeMediumEnv(), 3, "goal-0-16"))
    assert not np.array_equal(first, _rollout(medium, 4, "goal-0-16"))


def test_the_observation_is_the_ant_state_then_the_task_one_hot(medium):
    for i, task in enumerate(MEDIUM.tasks):
        obs, info = medium.reset(seed=0, options={"task": task})
        assert obs.dtype == np.float32 and obs.shape == (32,)
        np.testing.assert_allclose(obs[:29], medium.state, rtol=1e-6)
        np.testing.assert_array_equal(obs[29:], np.eye(3)[i])
        np.testing.assert_array_equal(obs[:2], info["xy"].astype(np.float32))


def test_evaluation_starts_at_the_start_cell_and_a_cell_option_moves_it(medium):
    start = MEDIUM.cell_center(MEDIUM.start)
    for seed in protocol.get("antmaze-medium", "cpu").eval_seeds:
        obs, _ = medium.reset(seed=seed)
        assert np.all(np.abs(obs[:2] - start) <= 0.1 + 1e-6)  # Ant-v5's reset noise only
    obs, _ = medium.reset(seed=0, options={"cell": (6, 6)})
    assert np.linalg.norm(obs[:2] - MEDIUM.cell_center((6, 6))) < 0.15
    with pytest.raises(ValueError, match="not a free cell"):
        medium.reset(seed=0, options={"cell": (0, 0)})
    with pytest.raises(ValueError, match="unknown antmaze-medium task"):
        medium.reset(seed=0, options={"task": "goal-1-1"})


def test_reward_one_within_the_radius_terminates_and_other_tasks_are_labels(medium):
    goal_cell = MEDIUM.goal_cells["goal-16-20"]
    obs, _ = medium.reset(seed=1, options={"task": "goal-16-20", "cell": goal_cell})
    _, reward, terminated, truncated, info = medium.step(np.zeros(8))
    assert np.linalg.norm(info["xy"] - MEDIUM.goal_xy("goal-16-20")) <= GOAL_RADIUS
    assert (reward, terminated, truncated, info["success"]) == (1.0, True, False, True)
    np.testing.assert_array_equal(info["successes"], [False, False, True])
    # The same place while performing another task: that task's reward is 0, nothing ends.
    medium.reset(seed=1, options={"task": "goal-20-4", "cell": goal_cell})
    _, reward, terminated, _, info = medium.step(np.zeros(8))
    assert (reward, terminated, info["success"]) == (0.0, False, False)
    assert info["successes"][2]


def test_truncation_at_1000_steps_is_not_termination(medium):
    medium.reset(seed=2, options={"task": "goal-16-20"})  # the start cell is far from the goal
    ends = [medium.step(np.zeros(8))[2:4] for _ in range(1000)]
    assert ends[-1] == (False, True) and set(ends[:-1]) == {(False, False)}


def test_images_are_refused():
    with pytest.raises(ValueError, match="no image observations"):
        AntMazeMediumEnv(images=True)


def test_the_evaluation_env_sits_behind_the_stability_guard():
    env = make_env(protocol.get("antmaze-medium", "smoke"))
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(8, np.float32))
    assert "unstable" not in info
    env.unwrapped.data.qvel[:] = np.nan  # a diverged simulation ends the episode, no success
    _, _, _, truncated, info = env.step(np.zeros(8, np.float32))
    assert truncated and info["unstable"] and not info["successes"].any()
    env.close()
