"""The goal-reaching ant: seeding, the reacher's observation, goals, reward, the maze's ant."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from benchmark.envs.antmaze.ant import (
    OBS_DIM,
    AntGoalEnv,
    GoalReacher,
    GoalTask,
    policy_observation,
    upside_down,
)

SHORT = GoalTask(episode_steps=60)


def _rollout(env, seed, steps=60):
    obs, info = env.reset(seed=seed)
    actions = np.random.default_rng(123).uniform(-1, 1, (steps, 8))
    out = [obs, info["goal"]]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out += [obs, reward, info["goal"]]
        if terminated or truncated:
            break
    return np.concatenate([np.ravel(x) for x in out])


def test_same_seed_same_episode_and_the_seed_matters():
    env = AntGoalEnv(SHORT)
    first = _rollout(env, 7)
    _rollout(env, 8)  # another episode in between: nothing carries over
    assert np.array_equal(first, _rollout(env, 7))
    assert np.array_equal(first, _rollout(AntGoalEnv(SHORT), 7))
    assert not np.array_equal(first, _rollout(env, 8))


def test_the_observation_is_proprioception_and_the_goal_direction():
    env = AntGoalEnv(SHORT)
    obs, info = env.reset(seed=0)
    state = env.state
    assert obs.shape == (OBS_DIM,) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[:27], state[2:], rtol=1e-6)
    toward = info["goal"] - state[:2]
    np.testing.assert_allclose(obs[27:], toward / np.linalg.norm(toward), rtol=1e-6)
    batch = policy_observation(np.stack([state, state]), np.stack([state[:2], info["goal"]]))
    assert batch.shape == (2, OBS_DIM)
    assert np.all(batch[0, 27:] == 0)  # at the target: no direction


def test_reward_is_the_velocity_towards_the_goal():
    env = AntGoalEnv(SHORT)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(30):
        xy, goal = env.state[:2], env.goal.copy()
        _, reward, terminated, _, info = env.step(rng.uniform(-1, 1, 8))
        u = (goal - xy) / np.linalg.norm(goal - xy)
        assert reward == pytest.approx(np.dot(info["xy"] - xy, u) / 0.05)
        if terminated:
            break


def test_goals_are_replaced_when_reached_or_missed():
    reach_all = AntGoalEnv(dataclasses.replace(SHORT, goal_radius=10.0))
    reach_all.reset(seed=0)
    _, _, _, _, info = reach_all.step(np.zeros(8))
    assert info["success"] and info["goals_reached"] == 1
    assert 2.0 <= np.linalg.norm(info["goal"] - info["xy"]) <= 6.0

    impatient = AntGoalEnv(dataclasses.replace(SHORT, goal_steps=5))
    _, info = impatient.reset(seed=0)
    goals = [info["goal"]]
    for t in range(1, 11):
        _, _, _, _, info = impatient.step(np.zeros(8))
        assert info["goals_missed"] == t // 5 and not info["success"]
        goals.append(info["goal"])
    assert np.array_equal(goals[0], goals[4]) and not np.array_equal(goals[4], goals[5])


def test_episodes_end_by_truncation_or_a_fall():
    env = AntGoalEnv(dataclasses.replace(SHORT, episode_steps=5))
    env.reset(seed=0)
    ends = [env.step(np.zeros(8))[2:4] for _ in range(5)]
    assert ends == [(False, False)] * 4 + [(False, True)]
    assert not upside_down(np.r_[0, 0, 0.55, 1, 0, 0, 0, np.zeros(22)])
    assert upside_down(np.r_[0, 0, 0.3, 0, 1, 0, 0, np.zeros(22)])  # 180 degrees about x
    tilted = np.r_[0, 0, 0.4, np.cos(0.4 * np.pi), np.sin(0.4 * np.pi), 0, 0, np.zeros(22)]
    rows = np.stack([np.r_[0, 0, 0.55, 1, 0, 0, 0, np.zeros(22)], tilted,  # 144 degrees: down
                     np.r_[0, 0, 0.3, 0, 1, 0, 0, np.zeros(22)]])
    np.testing.assert_array_equal(upside_down(rows), [False, True, True])  # one flag per row


def test_invalid_goal_tasks_are_refused():
    with pytest.raises(ValueError):
        GoalTask(goal_distance=(3.0, 1.0))
    with pytest.raises(ValueError):
        GoalTask(goal_radius=0.0)


def test_the_ant_is_the_mazes_ant():
    """The reacher trains on the body, physics and state layout AntMaze_*-v5 runs."""
    import gymnasium_robotics

    gym.register_envs(gymnasium_robotics)
    maze = gym.make("AntMaze_Medium_Diverse_GR-v5", include_cfrc_ext_in_observation=False)
    maze_ant = maze.unwrapped.ant_env
    ours = AntGoalEnv(SHORT).ant
    assert (maze_ant.frame_skip, maze_ant.dt) == (ours.frame_skip, ours.dt)
    # Same bodies, joints and actuators; the maze adds only wall geoms to the world body.
    for name in ("actuator_gear", "actuator_ctrlrange", "jnt_range", "dof_damping", "body_mass",
                 "body_inertia"):
        np.testing.assert_array_equal(getattr(maze_ant.model, name), getattr(ours.model, name),
                                      err_msg=name)
    walls = [maze_ant.model.geom(i).name for i in range(maze_ant.model.ngeom)]
    assert len(walls) - ours.model.ngeom == sum(n.startswith("block_") for n in walls)
    obs, _ = maze.reset(seed=0)
    assert obs["observation"].shape == (27,)  # qpos[2:] and qvel: our proprioception
    np.testing.assert_allclose(obs["observation"],
                               np.r_[maze_ant.data.qpos[2:], maze_ant.data.qvel])
    np.testing.assert_allclose(obs["achieved_goal"], maze_ant.data.qpos[:2])
    maze.close()


def test_a_reacher_acts_from_its_arrays():
    rng = np.random.default_rng(0)
    arrays = {"layers.0.weight": rng.standard_normal((4, OBS_DIM)),
              "layers.0.bias": rng.standard_normal(4),
              "layers.1.weight": rng.standard_normal((16, 4)), "layers.1.bias": np.zeros(16)}
    reacher = GoalReacher.from_arrays(arrays)
    assert (reacher.obs_dim, reacher.act_dim) == (OBS_DIM, 8)
    obs = rng.standard_normal((3, OBS_DIM))
    hidden = np.maximum(obs @ arrays["layers.0.weight"].T + arrays["layers.0.bias"], 0)
    mean = (hidden @ arrays["layers.1.weight"].T)[:, :8]
    np.testing.assert_allclose(reacher.act(obs), np.tanh(mean), rtol=1e-5)
    sampled = reacher.act(obs, np.random.default_rng(1))
    assert sampled.shape == (3, 8) and np.all(np.abs(sampled) <= 1)
    assert np.array_equal(sampled, reacher.act(obs, np.random.default_rng(1)))
