"""The image path: DrQ's conv encoder, the library's image batches, five methods on frames.

End to end on the tiny image datasets (multimodal/replay-tiny-v1, success-examples-tiny-v1): the
smoke protocol with ``images=True`` (the protocol's profiles stay fixed: an image smoke run is
the smoke protocol observed through the paper profile's frames), each method's paper-profile
config (``encoder = "conv"``, baselines/configs/multimodal-paper.toml) with small networks and
batches, trained and evaluated through the runner's own pieces (`benchmark.runner.loop.load_data`,
`benchmark.evaluate.make_env` / `evaluate_protocol`, a checkpoint through torch.save and
``torch.load(weights_only=True)`` as the runner's).
"""

import dataclasses
import io
import tracemalloc
from functools import cache

import gymnasium as gym
import numpy as np
import pytest
import torch

from baselines.ceborl import CEBORL
from baselines.components import encoders
from baselines.components.encoders import ConvEncoder, make_encoder, random_shift
from baselines.components.rewards import GoalDistance, LearnedClassifier
from baselines.rce_examples import EXAMPLE_BASED_RCE
from benchmark import protocol
from benchmark.agent import (
    IMAGE_KEY,
    STATE_KEY,
    AgentSpec,
    gather_transitions,
    load_method,
    run_config,
    sample_transitions,
)
from benchmark.data import get
from benchmark.evaluate import evaluate_protocol, make_env
from benchmark.runner.loop import load_data

METHODS = ("ceborl", "rce-examples", "oril", "d-cql", "bc")
TASK = "door-open"
SPACE = gym.spaces.Dict({"image": gym.spaces.Box(0, 255, (64, 64, 3), np.uint8),
                         "state": gym.spaces.Box(-np.inf, np.inf, (39,), np.float32)})
BATCH = 16


def _frames(n, seed=0):
    return torch.from_numpy(np.random.default_rng(seed).integers(0, 256, (n, 64, 64, 3),
                                                                  dtype=np.uint8))


# ------------------------------------------------------------------------------- the encoder


def test_conv_encoder_turns_uint8_frames_into_features():
    enc = make_encoder("conv", SPACE, torch.Generator().manual_seed(0))
    x = _frames(5)
    features = enc({IMAGE_KEY: x, STATE_KEY: torch.zeros(5, 39)})
    assert features.shape == (5, enc.out_dim) == (5, 50) and features.dtype == torch.float32
    assert torch.isfinite(features).all() and features.abs().max() <= 1.0  # tanh
    # Scaled to [0, 1] inside the encoder; the frames alone (a uint8 Box) read the same.
    torch.testing.assert_close(features, enc(x.float() / 255.0))
    torch.testing.assert_close(features, enc(x))
    assert x.dtype == torch.uint8  # the input is not cast in place
    # Pixels only: the state entry is not read.
    torch.testing.assert_close(features, enc({IMAGE_KEY: x, STATE_KEY: torch.ones(5, 39)}))
    again = make_encoder("conv", SPACE, torch.Generator().manual_seed(0))
    for a, b in zip(enc.parameters(), again.parameters(), strict=True):
        assert torch.equal(a, b)  # the init comes from the generator


def test_conv_refuses_state_and_identity_points_to_it():
    with pytest.raises(ValueError, match="encoder 'conv' reads images"):
        make_encoder("conv", gym.spaces.Box(-1, 1, (39,), np.float32))
    with pytest.raises(ValueError, match=r"one of \['conv'\]"):
        make_encoder("identity", SPACE)


def test_random_shift_is_a_clamped_translation_drawn_from_the_generator():
    x = _frames(8)
    a = random_shift(x, 4, torch.Generator().manual_seed(3))
    assert a.dtype == torch.uint8 and a.shape == x.shape
    assert torch.equal(a, random_shift(x, 4, torch.Generator().manual_seed(3)))
    assert not torch.equal(a, random_shift(x, 4, torch.Generator().manual_seed(4)))
    idx = torch.arange(64)
    for i in range(len(x)):  # each image: x moved by some (dy, dx) in [-4, 4]^2, edges repeated
        found = [(dy, dx) for dy in range(-4, 5) for dx in range(-4, 5)
                 if torch.equal(a[i], x[i][(idx + dy).clamp(0, 63)][:, (idx + dx).clamp(0, 63)])]
        assert found, i


def _learner(seed=0):
    config = dataclasses.replace(EXAMPLE_BASED_RCE, cql=dataclasses.replace(
        EXAMPLE_BASED_RCE.cql, encoder="conv", hidden_dims=(32, 32), num_samples=2))
    return CEBORL(SPACE, 4, config, seed, beta=0.1, mu=("uniform", "policy"))


def _batch(seed=0, b=8):
    rng = np.random.default_rng(seed)

    def obs():
        return {IMAGE_KEY: torch.from_numpy(rng.integers(0, 256, (b, 64, 64, 3), np.uint8)),
                STATE_KEY: torch.from_numpy(rng.normal(size=(b, 39)).astype(np.float32))}

    return {"observations": obs(), "next_observations": obs(), "future_observations": obs(),
            "success_observations": obs(),
            "actions": torch.from_numpy(rng.uniform(-1, 1, (b, 4)).astype(np.float32))}


def test_training_batches_are_shifted_from_the_learners_generator_and_act_never(monkeypatch):
    calls = []
    original = encoders.random_shift
    monkeypatch.setattr(encoders, "random_shift", lambda *a: calls.append(1) or original(*a))
    a, b = _learner(0), _learner(0)
    assert a.update(_batch()) == b.update(_batch())  # deterministic per seed
    assert len(calls) == 2 * 4  # s, the success examples, s' and s_{t+n} (n_step 10)
    assert a.update(_batch(1)) != _learner(1).update(_batch(1))
    obs = {k: v[0].numpy() for k, v in _batch(5)["observations"].items()}  # one env observation
    state = a._generator.get_state()
    calls.clear()
    action = a.act(obs)
    assert not calls and torch.equal(a._generator.get_state(), state)
    np.testing.assert_array_equal(action, a.act(obs))
    with torch.no_grad():  # the unaugmented features, as the env gave the frame
        x = torch.from_numpy(obs[IMAGE_KEY])[None]
        mean, _ = a.actor(a.encoder(x))
    np.testing.assert_allclose(action, torch.tanh(mean)[0].numpy(), rtol=1e-6, atol=1e-6)
    a.q_values(_batch()["observations"], _batch()["actions"])
    assert not calls


def test_the_encoder_trains_with_the_critic_and_the_actor_reads_it_detached(monkeypatch):
    learner = _learner()
    groups = learner.optimizer.param_groups
    enc = {id(p) for p in learner.encoder.parameters()}
    assert enc <= {id(p) for p in groups[0]["params"]}  # the critic's group, its lr
    assert not enc & {id(p) for p in groups[1]["params"]}
    actor_inputs, critic_for_actor = [], []
    actor, critic = learner.actor.forward, learner.critic.forward
    monkeypatch.setattr(learner.actor, "forward",
                        lambda x: actor_inputs.append(x.requires_grad) or actor(x))
    monkeypatch.setattr(learner.critic, "forward", lambda obs, a, detach=False: (
        detach and critic_for_actor.append(obs.requires_grad)) or critic(obs, a, detach))
    b = _batch()
    obs = learner.encode(b["observations"], augment=True)
    assert obs.requires_grad
    success = learner.encode(b["success_observations"], augment=True)
    with torch.no_grad():
        nxt = learner.encode(b["next_observations"], augment=True)
    loss, _ = learner.losses(obs, b["actions"], nxt, nxt, success, learner.sample_noise(8, 8))
    assert actor_inputs and not any(actor_inputs)  # the actor never sees live features
    assert critic_for_actor == [False]  # nor does the critic evaluated for the actor loss
    grads = torch.autograd.grad(loss, list(learner.encoder.parameters()))
    assert all(torch.isfinite(g).all() for g in grads) and any(g.abs().sum() > 0 for g in grads)


# ------------------------------------------------------------------ the library's image batches


@cache
def _loaded(name: str):
    p = dataclasses.replace(protocol.get("multimodal", "smoke"), images=True)
    for dataset_id in (p.dataset_id, p.success_examples_id):
        get(dataset_id)  # present in a fresh cache too (downloaded or regenerated)
    data, examples, _ = load_data(load_method(name), p, TASK)
    return p, data, examples


def test_image_batches_carry_the_rows_frames_and_states():
    _, data, examples = _loaded("ceborl")
    assert data.images.dtype == np.uint8 and examples[TASK].images.dtype == np.uint8
    rows = np.array([0, 5, 5, len(data) - 1])
    batch = gather_transitions(data, rows, images=True)
    plain = data.gather(rows)
    for key, index in (("observations", data.image_index), ("next_observations",
                                                            data.next_image_index)):
        assert set(batch[key]) == {IMAGE_KEY, STATE_KEY}
        np.testing.assert_array_equal(batch[key][IMAGE_KEY], data.images[index[rows]])
        np.testing.assert_array_equal(batch[key][STATE_KEY], plain[key])
    for key in ("actions", "terminated", "task_ids"):
        np.testing.assert_array_equal(batch[key], plain[key])
    assert "images" not in batch and "next_images" not in batch
    # Without images: exactly the state batch, from the same draws.
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    state = sample_transitions(data, a, 32)
    expected = data.gather(b.integers(0, len(data), size=32))
    assert state.keys() == expected.keys()
    for key in state:
        np.testing.assert_array_equal(state[key], expected[key])


# -------------------------------------------------------------------------- five methods, e2e


def _small(config):
    """The paper config with small networks and batches (the encoder kept)."""
    changes = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            changes[f.name] = _small(value)
        elif f.name in ("batch_size", "goal_batch_size"):
            changes[f.name] = BATCH
        elif f.name in ("hidden_dims", "hidden"):
            changes[f.name] = (32, 32)
        elif f.name == "num_samples":
            changes[f.name] = 2
        elif f.name == "steps":  # ORIL's classifier
            changes[f.name] = 5
    return dataclasses.replace(config, **changes)


def _encoders(config):
    """Every ``encoder`` field of a (nested) config."""
    out = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            out += _encoders(value)
        elif f.name == "encoder":
            out.append(value)
    return out


@pytest.fixture(scope="module")
def env():
    p, _, _ = _loaded("bc")
    e = make_env(p, TASK)
    yield e
    e.close()


@pytest.mark.parametrize("name", METHODS)
def test_trains_on_images_and_evaluates(name, env, monkeypatch):
    p, data, examples = _loaded(name)
    m = load_method(name)
    config = run_config(m, "multimodal", "paper")
    assert set(_encoders(config)) == {"conv"}, _encoders(config)  # multimodal-paper.toml
    config = _small(config)
    spec = AgentSpec("multimodal", p.tasks, TASK, env.observation_space, env.action_space, data,
                     examples, seed=0)
    assert spec.images
    seen = []  # what reaches an encoder: uint8 frames of one batch, never the dataset
    forward = ConvEncoder.forward
    monkeypatch.setattr(ConvEncoder, "forward", lambda self, obs, generator=None: seen.append(
        obs[IMAGE_KEY] if isinstance(obs, dict) else obs) or forward(self, obs, generator))
    # A second agent, for the resume check below, trained once first: lazy imports and first-call
    # kernels happen before the allocations are traced.
    other = m(config, dataclasses.replace(spec, seed=9))
    other.update(other.sample(np.random.default_rng(1)))
    seen.clear()
    tracemalloc.start()
    torch.manual_seed(0)
    agent = m(config, spec)
    rng = np.random.default_rng(0)
    for _ in range(4):
        info = agent.update(agent.sample(rng))
        assert info and all(np.isfinite(v) for v in info.values()), info
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert seen and {x.dtype for x in seen} == {torch.uint8}
    assert max(len(x) for x in seen) <= BATCH < len(data.images)
    assert peak < 4 * data.images.nbytes  # no float32 copy of the frames (4x their bytes)
    source = getattr(agent, "reward_source", None)
    if isinstance(source, GoalDistance):  # d-CQL: pixel distance to the examples' frames
        assert source.pixels and all(g.dtype == np.uint8 and g.shape[1:] == (64, 64, 3)
                                     for g in source.goals.values())
    if isinstance(source, LearnedClassifier):  # ORIL: the classifier reads frames too
        assert isinstance(source.encoder, ConvEncoder)

    outcomes = evaluate_protocol(agent.act, env, p, [TASK])[TASK]  # Dict observations
    assert [o.reset_seed for o in outcomes] == list(p.eval_seeds)

    buf = io.BytesIO()  # a checkpoint, as the runner writes and reads it
    torch.save(agent.state_dict(), buf)
    buf.seek(0)
    other.load_state_dict(torch.load(buf, weights_only=True))
    rng_b = np.random.default_rng()
    rng_b.bit_generator.state = rng.bit_generator.state
    assert ([agent.update(agent.sample(rng)) for _ in range(2)]
            == [other.update(other.sample(rng_b)) for _ in range(2)])
    obs, _ = env.reset(seed=1, options={"task": TASK})
    np.testing.assert_array_equal(agent.act(obs, TASK), other.act(obs, TASK))
