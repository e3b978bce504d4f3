import os

os.environ.setdefault("MUJOCO_GL", "egl")

import warnings  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from benchmark import protocol  # noqa: E402
from benchmark.data.episode import Behaviour  # noqa: E402
from benchmark.envs import get as get_domain  # noqa: E402
from benchmark.envs.multimodal import TASKS as MULTIMODAL_TASKS  # noqa: E402
from benchmark.envs.multimodal.env import (  # noqa: E402
    ACTION_REPEAT,
    ACTION_SCALE,
    AGENT_STEPS,
    IMAGE_SIZE,
    STATE_DIM,
    MultimodalEnv,
)
from benchmark.envs.multimodal.policies import Roller  # noqa: E402
from benchmark.evaluate import evaluate, make_env  # noqa: E402

# Per task: joint settings at the goal, just short of it, and (for the puck) relative to the goal.
GOAL_STATES = {
    "dial-turn": ({"dial": 1.6}, {"dial": 1.2}),
    "door-open": ({"door": -1.6}, {"door": -1.2}),
    "drawer-open": ({"drawer": -0.165}, {"drawer": -0.12}),
    "lever-pull": ({"lever": -np.pi / 2}, {"lever": -1.2}),
}


@pytest.fixture(scope="module")
def env():
    e = MultimodalEnv(images=True)
    yield e
    e.close()


@pytest.fixture(scope="module")
def roller():
    r = Roller(images=False)
    yield r
    r.close()


@pytest.fixture(scope="module")
def state_env():
    e = MultimodalEnv(images=False)
    yield e
    e.close()


def _at_goal(env, task, near_miss=False):
    """Put `task`'s object in (or just short of) its goal state."""
    if task == "plate-slide":
        goal = env.goals()["plate-slide"]
        puck = env.object_positions()["plate-slide"]
        dy = 0.15 if near_miss else 0.0
        env.set_joint_state(puck=(goal[0] - puck[0], goal[1] - puck[1] - dy))
    else:
        env.set_joint_state(**GOAL_STATES[task][int(near_miss)])


@pytest.mark.parametrize("images", [True, False])
def test_check_env(images):
    e = gym.make(get_domain("multimodal").env_id, task="door-open", images=images)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(e.unwrapped, skip_render_check=True)
    space = e.observation_space
    if images:
        assert space["image"].shape == (IMAGE_SIZE, IMAGE_SIZE, 3)
        assert space["image"].dtype == np.uint8
        assert space["state"].shape == (STATE_DIM,)
    else:
        assert isinstance(space, gym.spaces.Box) and space.shape == (STATE_DIM,)
    assert e.action_space.shape == (4,)
    e.close()


def test_render_mode_rgb_array():
    e = MultimodalEnv(images=False, render_mode="rgb_array")
    e.reset(seed=0)
    frame = e.render()
    assert frame.shape == (IMAGE_SIZE, IMAGE_SIZE, 3) and frame.dtype == np.uint8
    e.close()


@pytest.mark.parametrize("task", MULTIMODAL_TASKS)
def test_expert_solves_task_without_noise(roller, task):
    k = MULTIMODAL_TASKS.index(task)
    solved = [
        roller.rollout(task, Behaviour("expert"), seed).successes[:, k].any() for seed in range(10)
    ]
    assert np.mean(solved) >= 0.9, solved


@pytest.mark.parametrize("profile", ["cpu", "smoke"])
def test_experts_solve_the_protocols_evaluation_episodes(roller, profile):
    """The protocol's own evaluation path (its env, reset seeds and success) is solvable: the
    scripted experts, acting on the privileged state, succeed from every evaluation start."""
    p = protocol.get("multimodal", profile)
    env = make_env(p)
    base = env.unwrapped
    for task in p.tasks:
        expert = roller._experts[task]

        def policy(obs, t, expert=expert, task=task):
            return np.clip(expert.get_action(base.expert_observation(task)), -1, 1)

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Meta-World's saturated-gain warnings
            out = evaluate(policy, env, task, p.eval_seeds[:3])
        assert all(o.success for o in out), (task, out)
    env.close()


@pytest.mark.parametrize("task", MULTIMODAL_TASKS)
def test_success_fires_exactly_at_goal_state(state_env, task):
    env, k = state_env, MULTIMODAL_TASKS.index(task)
    env.reset(seed=5, options={"task": task})
    assert not env.successes().any()
    _at_goal(env, task, near_miss=True)
    assert not env.successes().any()
    env.reset(seed=5, options={"task": task})
    _at_goal(env, task)
    expected = np.zeros(len(MULTIMODAL_TASKS), dtype=bool)
    expected[k] = True
    np.testing.assert_array_equal(env.successes(), expected)


def test_info_success_is_the_current_tasks(state_env):
    env = state_env
    _, info = env.reset(seed=1, options={"task": "lever-pull"})
    assert info["success"] is False and info["successes"].shape == (5,)
    _at_goal(env, "lever-pull")
    _, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
    assert info["successes"][MULTIMODAL_TASKS.index("lever-pull")]
    assert info["success"] is True and reward == 1.0
    assert not terminated and not truncated


def test_images_not_blank_and_show_every_object(env):
    obs, _ = env.reset(seed=2)
    image = obs["image"]
    assert image.std() > 20, "image looks blank"
    for task in MULTIMODAL_TASKS:
        env.reset(seed=2)
        _at_goal(env, task)
        moved = env._render()
        changed = np.abs(moved.astype(int) - image.astype(int)).max(axis=-1) > 30
        assert changed.sum() >= 3, f"{task}: {changed.sum()} pixels changed"


def test_no_task_indicator_in_observation(env):
    first, _ = env.reset(seed=11, options={"task": MULTIMODAL_TASKS[0]})
    for task in MULTIMODAL_TASKS[1:]:
        obs, _ = env.reset(seed=11, options={"task": task})
        np.testing.assert_array_equal(obs["state"], first["state"])
        assert obs["image"].tobytes() == first["image"].tobytes()


def test_same_seed_same_image_bytes(env):
    other = MultimodalEnv(images=True, task="plate-slide")
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 4)).astype(np.float32)
    runs = []
    for e in (env, other, env):
        obs, _ = e.reset(seed=7, options={"task": "plate-slide"})
        frames = [obs["image"].tobytes()]
        for a in actions:
            frames.append(e.step(a)[0]["image"].tobytes())
        runs.append(frames)
    other.close()
    assert runs[0] == runs[1] == runs[2]
    obs, _ = env.reset(seed=8)
    assert obs["image"].tobytes() != runs[0][0]


def test_action_repeat_and_episode_length(state_env):
    env = state_env
    env.reset(seed=3)
    start = env.data.mocap_pos[0].copy()
    env.step(np.array([1.0, 0.0, 0.0, 0.0], np.float32))
    moved = env.data.mocap_pos[0] - start
    np.testing.assert_allclose(moved, [ACTION_REPEAT * ACTION_SCALE, 0.0, 0.0], atol=1e-12)
    for t in range(1, AGENT_STEPS):
        _, _, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
        assert not terminated
        assert truncated == (t == AGENT_STEPS - 1)
    with pytest.raises(RuntimeError):
        env.step(np.zeros(4, np.float32))


def test_roller_episode_shapes_and_determinism(roller):
    state_roller, roller = roller, Roller(images=True)
    behaviour = Behaviour("expert", noise=0.3, params=(("offset", 0.05),))
    a = roller.rollout("door-open", behaviour, seed=4)
    b = roller.rollout("door-open", behaviour, seed=4)
    assert a.length == AGENT_STEPS and a.task_id == MULTIMODAL_TASKS.index("door-open")
    assert a.observations.shape == (AGENT_STEPS + 1, STATE_DIM)
    assert a.images.shape == (AGENT_STEPS + 1, IMAGE_SIZE, IMAGE_SIZE, 3)
    assert a.rewards.shape == a.successes.shape == (AGENT_STEPS, 5)
    assert a.truncated[-1] and not a.truncated[:-1].any() and not a.terminated.any()
    for field in ("observations", "actions", "rewards", "successes", "images"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    # Rendering does not touch the dynamics: state-only replays measure the image datasets.
    c = state_roller.rollout("door-open", behaviour, seed=4)
    assert c.images is None
    for field in ("observations", "actions", "successes"):
        np.testing.assert_array_equal(getattr(a, field), getattr(c, field))
    roller.close()


def test_expert_data_moves_to_its_own_object(roller):
    for task in MULTIMODAL_TASKS:
        behaviour = Behaviour("expert", noise=0.3, params=(("truncate", 0.4),))
        ep = roller.rollout(task, behaviour, seed=0)
        hand = ep.observations[:, :3]
        k = 4 + 7 * MULTIMODAL_TASKS.index(task)
        own = np.linalg.norm(hand - ep.observations[:, k : k + 3], axis=1)
        assert own.min() < 0.15, f"{task}: hand never within 15 cm of its object"
        assert own[:20].min() < own[0] - 0.05, f"{task}: hand did not approach its object"


def test_unknown_behaviour_params_rejected(roller):
    with pytest.raises(ValueError):
        roller.rollout("dial-turn", Behaviour("expert", params=(("trunc", 0.5),)), seed=0)
    with pytest.raises(ValueError):
        roller.rollout("dial-turn", Behaviour("scripted"), seed=0)


def test_dataset_specs_validate_and_use_disjoint_seeds(roller):
    from benchmark.data.spec import get_spec

    replay = [get_spec(f"multimodal/{n}") for n in ("replay-v1", "replay-tiny-v1")]
    success = [
        get_spec(f"multimodal/{n}") for n in ("success-examples-v1", "success-examples-tiny-v1")
    ]
    assert [g.episodes for g in replay[0].groups] == [1500] * 5
    assert [g.examples for g in success[0].groups] == [200] * 5
    for spec in replay + success:
        assert spec.domain == "multimodal" and spec.images
        assert [g.task for g in spec.groups] == list(MULTIMODAL_TASKS)
        for g in spec.groups:  # every behaviour is one the roller accepts
            for b in g.behaviours:
                roller._policy(g.task, b.to_behaviour(), 0)
    assert all(s.kind == "transitions" for s in replay)
    assert all(s.kind == "success_examples" for s in success)
    seeds = [s.seed for s in replay + success]
    assert len(set(seeds)) == len(seeds), "replay and success sets must use different root seeds"
