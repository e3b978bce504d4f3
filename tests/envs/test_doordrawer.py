import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from benchmark.envs import get as get_domain
from benchmark.envs.doordrawer import TASKS as DOORDRAWER_TASKS
from benchmark.envs.doordrawer.env import (
    DOOR_OPEN_ANGLE,
    DRAWER_OPEN_POS,
    EPISODE_STEPS,
    OBS_DIM,
    SUCCESS_THRESHOLD,
    DoorDrawerEnv,
)


@pytest.fixture(scope="module")
def env():
    e = DoorDrawerEnv()
    yield e
    e.close()


# Unbounded positions (no clipping, unlike Meta-World) and the zeroed goal are deliberate.
@pytest.mark.filterwarnings("ignore:.*Box observation space")
def test_check_env_through_registry():
    made = gym.make(get_domain("doordrawer").env_id, task="drawer-close", images=False)
    check_env(made.unwrapped, skip_render_check=True)
    made.close()


def test_spaces(env):
    assert env.observation_space.shape == (OBS_DIM,) == (43,)
    assert env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)


@pytest.mark.parametrize("task", DOORDRAWER_TASKS)
def test_one_hot_and_hidden_goal(env, task):
    obs, info = env.reset(seed=3, options={"task": task})
    assert obs.dtype == np.float32 and obs.shape == (OBS_DIM,)
    one_hot = np.zeros(4, dtype=np.float32)
    one_hot[DOORDRAWER_TASKS.index(task)] = 1.0
    np.testing.assert_array_equal(obs[-4:], one_hot)
    np.testing.assert_array_equal(obs[36:39], 0.0)  # goal hidden
    np.testing.assert_array_equal(obs[:18], obs[18:36])  # previous frame = current at reset
    assert env.task == task
    obs, *_ = env.step(np.zeros(4, dtype=np.float32))
    np.testing.assert_array_equal(obs[-4:], one_hot)


def test_initial_states_of_the_close_tasks(env):
    env.reset(seed=0, options={"task": "door-close"})
    assert env.data.qpos[env._door_qpos] == pytest.approx(DOOR_OPEN_ANGLE)
    assert env.data.qpos[env._drawer_qpos] == pytest.approx(0.0)
    env.reset(seed=0, options={"task": "drawer-close"})
    assert env.data.qpos[env._door_qpos] == pytest.approx(0.0)
    assert env.data.qpos[env._drawer_qpos] == pytest.approx(DRAWER_OPEN_POS)
    for task in ("door-open", "drawer-open"):
        _, info = env.reset(seed=0, options={"task": task})
        assert not info["success"]


def test_reset_seed_really_seeds():
    a, b = DoorDrawerEnv(), DoorDrawerEnv()
    np.random.seed(0)  # Meta-World draws from the global RNG; we must not.
    obs_a, _ = a.reset(seed=11, options={"task": "door-open"})
    a.reset(seed=5)
    a.step(a.action_space.sample())
    obs_a2, _ = a.reset(seed=11, options={"task": "door-open"})
    np.random.seed(1)
    obs_b, _ = b.reset(seed=11, options={"task": "door-open"})
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(obs_a, obs_a2)
    obs_c, _ = b.reset(seed=12, options={"task": "door-open"})
    assert not np.array_equal(obs_a, obs_c)
    # Positions vary across seeds (door, drawer, hand).
    starts = np.array([b.reset(seed=s)[0][:18] for s in range(8)])
    assert (starts[:, [0, 1, 4, 5, 11]].std(axis=0) > 1e-3).all()


def _door_distances(env):
    handle = env.data.geom_xpos[env._handle][:2]
    return np.linalg.norm(handle - env.goals[:2, :2], axis=1)


def test_door_success_fires_exactly_within_threshold(env):
    env.reset(seed=4, options={"task": "door-open"})
    seen = set()
    for angle in np.linspace(-2.0, 0.0, 401):
        env.set_joint_positions(door=angle)
        dist = _door_distances(env)
        # The observed handle position is the one success is computed from.
        obs_handle = env._frame()[4:6]
        np.testing.assert_allclose(obs_handle, env.data.geom_xpos[env._handle][:2])
        expected = dist <= SUCCESS_THRESHOLD
        np.testing.assert_array_equal(env.successes()[:2], expected)
        seen.update((k, bool(v)) for k, v in enumerate(expected))
    assert seen == {(0, True), (0, False), (1, True), (1, False)}
    # The open start of door-close solves door-open, the closed door solves door-close.
    env.set_joint_positions(door=DOOR_OPEN_ANGLE)
    assert env.successes()[:2].tolist() == [True, False]
    env.set_joint_positions(door=0.0)
    assert env.successes()[:2].tolist() == [False, True]


def test_drawer_success_fires_exactly_within_threshold(env):
    env.reset(seed=5, options={"task": "drawer-open"})
    seen = set()
    for pos in np.linspace(-0.16, 0.0, 321):
        env.set_joint_positions(drawer=pos)
        handle_y = env._frame()[12]
        dist = np.abs(handle_y - env.goals[2:, 1])
        expected = dist <= SUCCESS_THRESHOLD + 1e-6
        near = np.abs(dist - SUCCESS_THRESHOLD) < 1e-6  # float32 obs vs float64 state
        got = env.successes()[2:]
        np.testing.assert_array_equal(got[~near], expected[~near])
        seen.update((k, bool(v)) for k, v in enumerate(expected))
    assert seen == {(0, True), (0, False), (1, True), (1, False)}
    env.set_joint_positions(drawer=-0.16)
    assert env.successes()[2:].tolist() == [True, False]
    env.set_joint_positions(drawer=0.0)
    assert env.successes()[2:].tolist() == [False, True]


def test_reward_is_success_and_no_termination_at_success(env):
    """Start door-close's scene but ask for door-open: success from step 1, no termination."""
    env.reset(seed=6, options={"task": "door-open"})
    env.set_joint_positions(door=DOOR_OPEN_ANGLE)
    rewards, terminated, truncated = [], [], []
    for _ in range(EPISODE_STEPS):
        _, r, term, trunc, info = env.step(np.zeros(4, dtype=np.float32))
        assert info["success"] == bool(info["successes"][0])
        assert info["successes"].shape == (4,) and info["successes"].dtype == bool
        rewards.append(r)
        terminated.append(term)
        truncated.append(trunc)
    assert rewards[0] == 1.0 and set(rewards) <= {0.0, 1.0}
    assert not any(terminated)
    assert truncated == [False] * (EPISODE_STEPS - 1) + [True]
    with pytest.raises(RuntimeError):
        env.step(np.zeros(4, dtype=np.float32))


def test_rejects_unknown_task(env):
    with pytest.raises(ValueError):
        env.reset(options={"task": "door-lock"})
    with pytest.raises(ValueError):
        DoorDrawerEnv(task="window-open")


@pytest.mark.parametrize("task", DOORDRAWER_TASKS)
def test_expert_observation_layout(env, task):
    env.reset(seed=2, options={"task": task})
    eo = env.expert_observation()
    assert eo.shape == (39,)
    frame = env._frame()
    np.testing.assert_allclose(eo[:4], frame[:4])
    obj = frame[4:7] if task.startswith("door") else frame[11:14]
    np.testing.assert_allclose(eo[4:7], obj)
    np.testing.assert_allclose(eo[-3:], env.goals[DOORDRAWER_TASKS.index(task)])
