"""The shared network pieces: the encoder registry, the MLP builder and the action scaler."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch

from baselines import bc, no_sharing, rce
from baselines.components import encoders
from baselines.components.networks import ActionScaler, mlp
from benchmark.agent import AgentSpec

IMAGE_SPACES = [
    gym.spaces.Dict({"image": gym.spaces.Box(0, 255, (8, 8, 3), np.uint8),
                     "state": gym.spaces.Box(-np.inf, np.inf, (5,), np.float32)}),
    gym.spaces.Box(0, 255, (8, 8, 3), np.uint8),
]


def test_identity_flattens_a_state_box():
    enc = encoders.make_encoder("identity", gym.spaces.Box(-1, 1, (3, 4), np.float32))
    assert enc.out_dim == 12 and not list(enc.parameters())
    x = torch.randn(5, 3, 4)
    torch.testing.assert_close(enc(x), x.reshape(5, 12), rtol=0, atol=0)


@pytest.mark.parametrize("space", IMAGE_SPACES)
def test_identity_refuses_images_and_names_the_setting(space):
    with pytest.raises(ValueError, match=r"encoder 'identity'.*holds images.*`encoder`"):
        encoders.make_encoder("identity", space)


def test_the_message_names_registered_image_encoders(monkeypatch):
    monkeypatch.setitem(encoders.ENCODERS, "tiny-cnn", lambda space: None)
    monkeypatch.setattr(encoders, "IMAGE_ENCODERS", {*encoders.IMAGE_ENCODERS, "tiny-cnn"})
    with pytest.raises(ValueError, match=r"one of \['conv', 'tiny-cnn'\]"):
        encoders.make_encoder("identity", IMAGE_SPACES[0])
    with pytest.raises(ValueError, match="no encoder 'cnn'.*registered"):
        encoders.make_encoder("cnn", IMAGE_SPACES[0])


@pytest.mark.parametrize("module", [bc, no_sharing, rce])
def test_every_learner_asks_the_registry_for_its_encoder(module):
    """An image space fails at construction, in the registry, for BC, CQL and RCE alike."""
    spec = AgentSpec("multimodal", ("dial-turn",), "dial-turn", IMAGE_SPACES[0],
                     gym.spaces.Box(-1, 1, (4,), np.float32), None, None, 0)
    with pytest.raises(ValueError, match="encoder 'identity'") as err:
        module.make(module.Config(), spec)
    assert err.traceback[-1].path.name == "encoders.py"


def test_mlp_init_comes_from_its_generator_not_the_global_rng():
    torch.manual_seed(0)
    a = mlp([3, 8, 2], torch.Generator().manual_seed(1))
    torch.manual_seed(99)
    b = mlp([3, 8, 2], torch.Generator().manual_seed(1))
    for pa, pb in zip(a.parameters(), b.parameters(), strict=True):
        assert torch.equal(pa, pb)
    x = torch.randn(4, 3)
    lin0, lin1 = a.layers
    torch.testing.assert_close(a(x), lin1(torch.relu(lin0(x))), rtol=0, atol=0)


def test_action_scaler_round_trips_a_box():
    scaler = ActionScaler(gym.spaces.Box(np.array([0.0, -2.0]), np.array([1.0, 6.0])))
    env = np.array([[0.0, -2.0], [1.0, 6.0], [0.25, 2.0]], np.float32)
    unit = scaler.to_unit(env)
    np.testing.assert_allclose(unit, [[-1, -1], [1, 1], [-0.5, 0]])
    np.testing.assert_allclose(scaler.to_env(unit), env)
    np.testing.assert_allclose(scaler.to_env(torch.from_numpy(unit)).numpy(), env)
    identity = ActionScaler(gym.spaces.Box(-1, 1, (2,), np.float32))
    assert identity.to_unit(env) is env
    with pytest.raises(ValueError, match="bounded"):
        ActionScaler(gym.spaces.Box(-np.inf, np.inf, (2,), np.float32))


def test_standardize_fits_the_data_and_leaves_the_indicator_and_constants_alone():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(3.0, 0.05, (500, 2)), np.full((500, 1), 7.0),
                        np.eye(2)[rng.integers(0, 2, 500)]], axis=1).astype(np.float32)
    enc = encoders.make_encoder("standardize", gym.spaces.Box(-np.inf, np.inf, (5,), np.float32))
    assert not list(enc.parameters())  # fixed statistics, never trained
    torch.testing.assert_close(enc(torch.from_numpy(x)), torch.from_numpy(x))  # identity unfitted
    enc.fit(x, keep=slice(3, 5))
    z = enc(torch.from_numpy(x)).numpy()
    np.testing.assert_allclose(z[:, :2].mean(0), 0.0, atol=1e-4)
    np.testing.assert_allclose(z[:, :2].std(0), 1.0, atol=1e-3)
    assert np.all(z[:, 2] == 0.0)  # a constant dimension loses its mean, keeps its scale
    np.testing.assert_array_equal(z[:, 3:], x[:, 3:])  # the one-hot as it was
    again = encoders.make_encoder("standardize",
                                  gym.spaces.Box(-np.inf, np.inf, (5,), np.float32))
    again.load_state_dict(enc.state_dict())  # the statistics travel with the checkpoint
    torch.testing.assert_close(again(torch.from_numpy(x)), enc(torch.from_numpy(x)), rtol=0,
                               atol=0)
    with pytest.raises(ValueError, match="standardize.*finite"):
        enc.fit(np.full((3, 5), np.nan))
    with pytest.raises(ValueError, match="encoder 'identity'.*holds images"):
        encoders.make_encoder("standardize", IMAGE_SPACES[1])


@pytest.mark.parametrize("module", [no_sharing, rce])
def test_a_multitask_agent_fits_its_standardize_encoder_to_its_data(module, toy_spec):
    """CQL and RCE agents alike: the statistics are the data's, the task indicator excluded."""
    from benchmark.agent import load_method, methods
    from benchmark.tasks import task_indicator

    name = module.__name__.rsplit(".", 1)[-1].replace("_", "-")
    spec, env = toy_spec(load_method(methods()[name]))
    data = spec.data
    env.close()
    cfg = module.Config()
    cql = dataclasses.replace(cfg.cql if module is no_sharing else cfg.rce.cql,
                              encoder="standardize")
    cfg = dataclasses.replace(cfg, **({"cql": cql} if module is no_sharing else
                                      {"rce": dataclasses.replace(cfg.rce, cql=cql)}))
    enc = module.make(cfg, spec).learner.encoder
    ind = task_indicator("toy").slice
    obs = np.asarray(data.observations, np.float64)
    state = np.ones(obs.shape[1], bool)
    state[ind] = False
    np.testing.assert_allclose(enc.mean.numpy()[state], obs.mean(0)[state], rtol=1e-5)
    assert np.all(enc.mean.numpy()[ind] == 0.0) and np.all(enc.std.numpy()[ind] == 1.0)
