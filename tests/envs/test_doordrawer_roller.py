import numpy as np
import pytest

from benchmark.data.episode import Behaviour, Episode
from benchmark.envs import make_roller
from benchmark.envs.doordrawer import TASKS as DOORDRAWER_TASKS
from benchmark.envs.doordrawer.env import EPISODE_STEPS, OBS_DIM
from benchmark.envs.doordrawer.policies import Roller

FIELDS = ("observations", "actions", "terminated", "truncated", "rewards", "successes")


@pytest.fixture(scope="module")
def roller():
    return make_roller("doordrawer")


def _same(a: Episode, b: Episode) -> bool:
    return all(getattr(a, f).tobytes() == getattr(b, f).tobytes() for f in FIELDS) and (
        a.task_id,
        a.reset_seed,
        a.policy,
    ) == (b.task_id, b.reset_seed, b.policy)


def test_make_roller(roller):
    assert isinstance(roller, Roller)
    with pytest.raises(ValueError):
        make_roller("antmaze")


@pytest.mark.parametrize("task", DOORDRAWER_TASKS)
def test_scripted_expert_solves_its_task(roller, task):
    tid = DOORDRAWER_TASKS.index(task)
    expert = Behaviour("expert")
    solved = [roller.rollout(task, expert, s).successes[:, tid].any() for s in range(10)]
    assert np.mean(solved) >= 0.9, solved


def test_episode_record(roller):
    ep = roller.rollout("drawer-close", Behaviour("expert", noise=0.3), 7)
    assert ep.task_id == 3 and ep.reset_seed == 7 and ep.policy == "expert(noise=0.3)"
    assert ep.length == EPISODE_STEPS
    assert ep.observations.shape == (EPISODE_STEPS + 1, OBS_DIM)
    assert ep.observations.dtype == np.float32 and ep.actions.dtype == np.float32
    assert ep.actions.shape == (EPISODE_STEPS, 4) and np.abs(ep.actions).max() <= 1.0
    assert not ep.terminated.any()
    assert ep.truncated.tolist() == [False] * (EPISODE_STEPS - 1) + [True]
    assert ep.successes.shape == (EPISODE_STEPS, 4) and ep.successes.dtype == bool
    np.testing.assert_array_equal(ep.rewards, ep.successes.astype(np.float32))
    np.testing.assert_array_equal(ep.observations[:, -4:], np.tile([0, 0, 0, 1], (201, 1)))
    assert ep.images is None


@pytest.mark.parametrize(
    "behaviour",
    [
        Behaviour("expert", noise=0.5),
        Behaviour("expert", noise=0.3, params=(("truncate", 0.3),)),
        Behaviour("random"),
        Behaviour("waypoints", noise=0.3),
    ],
    ids=lambda b: b.name,
)
def test_same_seed_same_episode_different_seed_differs(roller, behaviour):
    a = roller.rollout("door-open", behaviour, 123)
    roller.rollout("drawer-close", behaviour, 5)  # state left behind must not matter
    b = Roller().rollout("door-open", behaviour, 123)
    c = roller.rollout("door-open", behaviour, 124)
    assert _same(a, b)
    assert not np.array_equal(a.observations, c.observations)
    assert not np.array_equal(a.actions, c.actions)


def test_policy_noise_is_not_the_reset_stream(roller):
    # gymnasium seeds the reset with PCG64(SeedSequence(seed)); the policy must use another
    # stream, otherwise its first uniform draws would replay the env's start-state draws.
    ep = roller.rollout("door-open", Behaviour("random"), 9)
    replay = np.random.default_rng(9).uniform(-1, 1, size=4).astype(np.float32)
    assert not np.allclose(ep.actions[0], replay)


def test_truncate_switches_from_expert_to_random(roller):
    full = roller.rollout("door-open", Behaviour("expert"), 3)
    half = roller.rollout("door-open", Behaviour("expert", params=(("truncate", 0.5),)), 3)
    np.testing.assert_array_equal(full.actions[:100], half.actions[:100])
    assert not np.allclose(full.actions[100:], half.actions[100:])


def test_other_task_expert_acts_in_this_tasks_episode(roller):
    ep = roller.rollout("door-open", Behaviour("expert", params=(("other_task", 2),)), 1)
    assert ep.task_id == 0 and ep.observations[0, -4:].tolist() == [1, 0, 0, 0]
    assert ep.successes[:, 2].any()  # the drawer got opened
    assert not ep.successes[:, 0].any()


def test_waypoints_cover_more_than_random(roller):
    def spread(b):
        hands = [roller.rollout("door-open", b, s).observations[:, :3] for s in range(3)]
        return np.mean([h.std(axis=0).sum() for h in hands])

    assert spread(Behaviour("waypoints", noise=0.3)) > 3 * spread(Behaviour("random"))


def test_attempts_rejection_samples_successful_episodes(roller):
    plain = Behaviour("expert", noise=0.1)
    seed = 537266696  # a start where Meta-World's drawer-open expert misses the handle
    assert not roller.rollout("drawer-open", plain, seed).successes[:, 2].any()
    ep = roller.rollout("drawer-open", Behaviour("expert", 0.1, params=(("attempts", 3),)), seed)
    assert ep.successes[:, 2].any()
    assert ep.reset_seed != seed and ep.reset_seed % 2 == seed % 2 and ep.reset_seed < 2**63
    replay = roller.rollout("drawer-open", plain, ep.reset_seed)
    np.testing.assert_array_equal(replay.observations, ep.observations)
    np.testing.assert_array_equal(replay.actions, ep.actions)


def test_rejects_unknown_behaviours_and_params(roller):
    with pytest.raises(ValueError):
        roller.rollout("door-open", Behaviour("sac"), 0)
    with pytest.raises(ValueError):
        roller.rollout("door-open", Behaviour("expert", params=(("truncte", 0.5),)), 0)
    with pytest.raises(ValueError):
        roller.rollout("door-open", Behaviour("expert", params=(("truncate", 1.5),)), 0)
    with pytest.raises(ValueError):
        roller.rollout("door-lock", Behaviour("expert"), 0)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_images_are_aligned_with_observations():
    try:
        r = Roller(images=True)
        r.env.reset(seed=0)
        r.env.render()
    except Exception as exc:  # no offscreen GL here (set MUJOCO_GL=egl or osmesa)
        pytest.skip(f"offscreen rendering unavailable: {exc}")
    ep = r.rollout("door-open", Behaviour("expert"), 0)
    assert ep.images.shape == (EPISODE_STEPS + 1, 64, 64, 3) and ep.images.dtype == np.uint8
    assert ep.images[0].std() > 0 and not np.array_equal(ep.images[0], ep.images[-1])
    r.env.close()


def test_start_option_places_one_task_at_another_tasks_start(roller):
    """``start``: door-open data from door-close's start (door open), door-open one-hot."""
    base = roller.rollout("door-open", Behaviour("random"), 4)
    moved = roller.rollout("door-open", Behaviour("random", params=(("start", 1),)), 4)
    close = roller.rollout("door-close", Behaviour("random"), 4)
    assert moved.task_id == 0 and moved.policy == "random(noise=0,start=1)"
    np.testing.assert_array_equal(moved.observations[:, -4:], np.tile([1, 0, 0, 0], (201, 1)))
    # The first state is door-close's own start for this seed (same draws), not door-open's.
    np.testing.assert_array_equal(moved.observations[0, :39], close.observations[0, :39])
    assert np.abs(moved.observations[0, :39] - base.observations[0, :39]).max() > 0.1
    # The episode's task is door-open: the door starts wide open, so it is solved at step 0
    # (rewards are the oracle labels of all four tasks, column 0 is door-open's).
    assert moved.successes[0, 0] and not close.successes[0, 1] and moved.rewards[0, 0] == 1.0


def test_start_option_is_checked(roller):
    with pytest.raises(ValueError, match="start"):
        roller.rollout("door-open", Behaviour("random", params=(("start", 4),)), 0)
