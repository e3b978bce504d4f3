"""The shared network pieces: the encoder registry, the MLP builder and the action scaler."""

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
