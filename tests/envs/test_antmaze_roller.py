"""The AntMaze roller: D4RL-style behaviours, seeding, the pluggable reacher, a missing one."""

import numpy as np
import pytest

from benchmark import envs
from benchmark.data import Behaviour
from benchmark.envs.antmaze import ant
from benchmark.envs.antmaze.ant import OBS_DIM, GoalReacher
from benchmark.envs.antmaze.maze import MEDIUM
from benchmark.envs.antmaze.policies import MediumRoller, MissingReacherError


def _stub_reacher(seed=0):
    """A small random network in the reacher's layout: a stand-in for the trained weights."""
    rng = np.random.default_rng(seed)
    return GoalReacher.from_arrays({
        "layers.0.weight": rng.standard_normal((16, OBS_DIM)), "layers.0.bias": np.zeros(16),
        "layers.1.weight": rng.standard_normal((16, 16)), "layers.1.bias": np.zeros(16)})


@pytest.fixture(scope="module")
def roller():
    r = MediumRoller(reacher=_stub_reacher())
    yield r
    r.close()


FIELDS = ("observations", "actions", "rewards", "successes", "terminated", "truncated")


@pytest.mark.parametrize("behaviour", [
    Behaviour("diverse", noise=0.2, params=(("goal_steps", 50.0),)),
    Behaviour("expert", noise=0.2), Behaviour("random", params=(("random_start", 1.0),))])
def test_same_seed_same_episode_and_the_seed_matters(roller, behaviour):
    a = roller.rollout("goal-0-16", behaviour, 11)
    roller.rollout("goal-20-4", behaviour, 5)  # state left behind must not matter
    b = roller.rollout("goal-0-16", behaviour, 11)
    c = roller.rollout("goal-0-16", behaviour, 12)
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert not np.array_equal(a.observations, c.observations)
    assert a.length == 1000 and a.truncated[-1] and not a.terminated.any()
    assert a.rewards.shape == (1000, 3) and a.policy == behaviour.name


def test_diverse_starts_anywhere_but_the_task_goal_and_replaces_goals(roller):
    starts = set()
    before = dict(roller.goal_stats)
    for seed in range(8):
        ep = roller.rollout("goal-20-4", Behaviour("diverse", params=(("goal_steps", 20.0),)),
                            seed)
        starts.add(MEDIUM.free_cell_of(ep.observations[0, :2]))
    assert len(starts) >= 4 and MEDIUM.goal_cells["goal-20-4"] not in starts
    # 1000 steps with a goal timing out every 20: ~50 goals ended per episode, all counted.
    ended = sum(roller.goal_stats.values()) - sum(before.values())
    assert 8 * 45 <= ended <= 8 * 51


def test_expert_and_random_start_at_the_start_cell_unless_asked(roller):
    start = MEDIUM.cell_center(MEDIUM.start)
    for behaviour in (Behaviour("expert"), Behaviour("random")):
        ep = roller.rollout("goal-16-20", behaviour, 3)
        assert np.linalg.norm(ep.observations[0, :2] - start) < 0.15
    ep = roller.rollout("goal-16-20", Behaviour("random", params=(("start_goal", 2.0),)), 3)
    assert ep.length == 1 and ep.terminated[0] and ep.rewards[0, 2] == 1.0  # own goal: ends
    ep = roller.rollout("goal-16-20", Behaviour("random", params=(("start_goal", 0.0),)), 3)
    assert ep.rewards[:, 0].sum() > 0 and not ep.terminated.any()  # another task's reward only
    with pytest.raises(ValueError, match="start_goal"):
        roller.rollout("goal-16-20", Behaviour("random", params=(("start_goal", 3.0),)), 3)


def test_actions_are_the_reachers_toward_the_waypoint_plus_clipped_noise(roller):
    """The expert's first action is the reacher's at the first waypoint (no noise)."""
    ep = roller.rollout("goal-16-20", Behaviour("expert"), 4)
    state = ep.observations[0, :29].astype(np.float64)
    waypoint = roller.planner.waypoint(state[:2], MEDIUM.goal_xy("goal-16-20"))
    want = roller.reacher().act(ant.policy_observation(state, waypoint))
    np.testing.assert_allclose(ep.actions[0], want, atol=1e-5)
    noisy = roller.rollout("goal-16-20", Behaviour("expert", noise=5.0), 4)
    assert np.abs(noisy.actions).max() == 1.0 and not np.array_equal(noisy.actions, ep.actions)


def test_a_missing_reacher_names_the_file_and_the_command(monkeypatch, tmp_path):
    from benchmark import paths

    monkeypatch.setattr(paths, "datasets_root", lambda: tmp_path)
    roller = envs.make_roller("antmaze-medium")
    roller.rollout("goal-20-4", Behaviour("random"), 0)  # needs nothing trained
    with pytest.raises(MissingReacherError, match="manifest.json does not exist.*make ant-reacher"):
        roller.rollout("goal-20-4", Behaviour("diverse", noise=0.2), 0)


def test_the_behaviour_names_its_reacher_version(monkeypatch, tmp_path):
    from benchmark import paths

    monkeypatch.setattr(paths, "datasets_root", lambda: tmp_path)
    roller = envs.make_roller("antmaze-medium")
    with pytest.raises(MissingReacherError, match="ant-goal-reacher-v2/manifest.json does not"):
        roller.rollout("goal-20-4", Behaviour("diverse", params=(("reacher", 2.0),)), 0)
    with pytest.raises(MissingReacherError, match="ant-goal-reacher-v1/manifest.json does not"):
        roller.rollout("goal-20-4", Behaviour("expert"), 0)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="reacher must be an artifact version"):
            roller.rollout("goal-20-4", Behaviour("diverse", params=(("reacher", bad),)), 0)
    with pytest.raises(ValueError, match="reacher"):  # random walks without one
        roller.rollout("goal-20-4", Behaviour("random", params=(("reacher", 2.0),)), 0)


def test_end_on_fall_truncates_the_step_the_ant_lands_on_its_back(roller):
    plain, cut = Behaviour("random"), Behaviour("random", params=(("end_on_fall", 1.0),))
    for seed in range(40):  # a random ant lands on its back within 1000 steps in most episodes
        whole = roller.rollout("goal-0-16", plain, seed)
        down = [ant.upside_down(s) for s in whole.observations[1:]]
        if any(down):
            break
    else:
        pytest.fail("no random episode of 40 fell")
    fall = down.index(True) + 1  # transitions up to and including the fall
    ep = roller.rollout("goal-0-16", cut, seed)
    assert len(ep.actions) == fall < len(whole.actions)
    assert ep.truncated[-1] and not ep.truncated[:-1].any() and not ep.terminated.any()
    np.testing.assert_array_equal(ep.observations, whole.observations[:fall + 1])
    np.testing.assert_array_equal(ep.actions, whole.actions[:fall])
    with pytest.raises(ValueError, match="end_on_fall must be 0 or 1"):
        roller.rollout("goal-0-16", Behaviour("random", params=(("end_on_fall", 2.0),)), 0)
