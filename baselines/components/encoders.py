"""Observation encoders, found by name: the ``encoder`` field of a learner's config.

An encoder turns a batch of observations (B, *shape) into features (B, out_dim) that the actor and
critics read (OGBench's agents find theirs the same way: a dict and an ``encoder`` config field).
Registered here:

- ``identity`` - flattens a state Box; refuses image observations (configure an image encoder).
- ``standardize`` - a state Box, each dimension shifted and scaled by the training data's mean
  and standard deviation (`Standardize`; fitted once when the agent is built, the task
  indicator left as it is), as TD3+BC (Fujimoto and Gu 2021) and CORL's CQL do for D4RL.
- ``conv`` - the convolutional encoder of DrQ (Kostrikov, Yarats and Fergus 2020, "Image
  Augmentation Is All You Need: Regularizing Deep RL from Pixels", which keeps the encoder of
  SAC-AE, Yarats et al. 2019): for ``Dict(image, state)`` observations
  (`benchmark.agent.IMAGE_KEY`) or a uint8 image Box, four 3x3 convolutions with 32 channels
  (stride 2, then 1, 1, 1) and ReLU, flattened, a linear layer to 50 features, LayerNorm and
  tanh; DrQ-v2's orthogonal init. Pixels only: the ``state`` entry of an image observation is
  not read (the example-based paper learns from the 64x64 images). On 64x64 frames the last
  feature map is 25x25x32; one forward is ~22M multiply-adds per frame, so on one CPU thread an
  image update costs several times a state update (perf/bench_images.py).

An encoder's ``forward(obs, generator=None)`` receives observations as they come in batches and
from the env (`benchmark.agent`: arrays, or ``{image, state}`` dicts of tensors): images arrive as
uint8 and are cast to float in [0, 1] inside the encoder, one batch at a time, so no float copy
of a dataset's frames ever exists. An encoder whose ``augmented`` is True applies its training
augmentation when given a generator (DrQ's random shift, `random_shift`, drawn from the
learner's own torch.Generator so training stays deterministic per seed) and never without one:
``act`` and every evaluation pass no generator.

A new encoder is a factory ``(observation_space, generator=None) -> Encoder`` registered with
`register`; every learner that reads ``config.encoder`` can use it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from torch import Tensor, nn

from benchmark.agent import IMAGE_KEY


class Encoder(nn.Module):
    """An observation encoder: ``forward(obs (B, *shape), generator=None) -> (B, out_dim)``."""

    out_dim: int
    """Size of the features."""
    augmented: bool = False
    """Whether ``forward`` augments its input when given a generator (training batches only)."""


EncoderFactory = Callable[..., Encoder]
"""``factory(observation_space, generator=None) -> Encoder``; `generator` seeds its init."""
ENCODERS: dict[str, EncoderFactory] = {}
IMAGE_ENCODERS: set[str] = set()
"""The registered encoders that read images (the ones a state encoder's refusal suggests)."""


def register(name: str, images: bool = False) -> Callable[[EncoderFactory], EncoderFactory]:
    """Register ``factory(observation_space, generator=None) -> Encoder`` under `name`.

    `images`: the encoder reads image observations (listed in `IMAGE_ENCODERS`).
    """

    def wrap(factory: EncoderFactory) -> EncoderFactory:
        if name in ENCODERS:
            raise ValueError(f"encoder {name!r} is registered twice")
        ENCODERS[name] = factory
        if images:
            IMAGE_ENCODERS.add(name)
        return factory

    return wrap


def make_encoder(name: str, observation_space: spaces.Space,
                 generator: torch.Generator | None = None) -> Encoder:
    """The encoder `name` for `observation_space`, its parameters drawn from `generator`.

    Raises:
        ValueError: No encoder of that name, or the encoder cannot read the space (e.g.
            ``identity`` on image observations).
    """
    try:
        factory = ENCODERS[name]
    except KeyError:
        raise ValueError(f"no encoder {name!r}; registered: {sorted(ENCODERS)}") from None
    return factory(observation_space, generator=generator)


def has_images(space: spaces.Space) -> bool:
    """Whether `space` is, or contains, an image (a uint8 Box of shape (H, W, C))."""
    if isinstance(space, spaces.Dict):
        return any(has_images(s) for s in space.spaces.values())
    if isinstance(space, spaces.Tuple):
        return any(has_images(s) for s in space.spaces)
    return isinstance(space, spaces.Box) and space.dtype == np.uint8 and len(space.shape) == 3


def as_tensors(observations: Any, dtype: Any = None,
               device: str | torch.device | None = None) -> Any:
    """An observation batch (array, tensor, or dict of them) as tensors, without copying.

    Plain arrays are cast to `dtype` (if given); the entries of an image observation keep their
    own dtypes (uint8 frames stay uint8: the encoder casts them, one batch at a time).
    """
    if isinstance(observations, Mapping):
        return {k: as_tensors(v, device=device) for k, v in observations.items()}
    if isinstance(observations, Tensor):
        return observations if device is None else observations.to(device)
    x = torch.from_numpy(np.ascontiguousarray(observations, dtype))
    return x if device is None else x.to(device)


def one_observation(observation: Any, space: spaces.Space) -> tuple[Any, bool]:
    """One observation or a batch as tensors with a batch axis, and whether it was one.

    A state Box's observation is cast to float32 and reshaped to (B, *shape); an image
    observation's entries keep their dtypes and gain the batch axis when they are a single one.
    """
    if isinstance(space, spaces.Dict):
        x = {k: torch.as_tensor(np.asarray(v)) for k, v in observation.items()}
        single = tuple(x[IMAGE_KEY].shape) == tuple(space[IMAGE_KEY].shape)
        return ({k: v.unsqueeze(0) for k, v in x.items()} if single else x), single
    x = torch.as_tensor(np.asarray(observation, dtype=np.float32))
    single = x.shape == space.shape
    return x.reshape(-1, *space.shape), single


class Flatten(Encoder):
    """The identity on state: (B, *shape) -> (B, prod(shape)), a view, no parameters."""

    def __init__(self, shape: tuple[int, ...]):
        super().__init__()
        self.shape = tuple(shape)
        self.out_dim = math.prod(self.shape)

    def forward(self, obs: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Flatten every axis after the batch axis (`generator` unused: no augmentation)."""
        return obs.reshape(obs.shape[0], self.out_dim)


@register("identity")
def identity(observation_space: spaces.Space,
             generator: torch.Generator | None = None) -> Encoder:
    """State observations as they are (flattened); image observations are refused."""
    if has_images(observation_space):
        image_encoders = sorted(IMAGE_ENCODERS)
        choice = (f"one of {image_encoders}" if image_encoders
                  else "an image encoder (none is registered)")
        raise ValueError(
            f"encoder 'identity' reads state observations, but the observation space "
            f"{observation_space} holds images: set the method config's `encoder` to {choice}, "
            f"or run a state profile")
    if not isinstance(observation_space, spaces.Box):
        raise ValueError(f"encoder 'identity' needs a Box observation space, got "
                         f"{observation_space}")
    return Flatten(observation_space.shape)


class Standardize(Flatten):
    """State features ``(x - mean) / std`` per dimension, the statistics of the training data.

    Fixed, not trained: buffers (saved in the state dict) that start as the identity and are set
    once by `fit` from the dataset's observations before the first update. A dimension the data
    hold constant keeps its scale (std 1: it only loses its mean), and the ``keep`` ones (a
    one-hot task indicator, already on the unit scale and relabeled per batch) stay as they are:
    standardised by door/drawer's task mix, a 2K-transition task's indicator would read ~12.
    """

    MIN_STD = 1e-6
    """Below this a dimension counts as constant."""

    def __init__(self, shape: tuple[int, ...]):
        super().__init__(shape)
        self.register_buffer("mean", torch.zeros(self.out_dim))
        self.register_buffer("std", torch.ones(self.out_dim))

    def fit(self, observations: np.ndarray, keep: slice | None = None) -> None:
        """Set the statistics from `observations` (N, *shape); the dims in `keep` untouched."""
        x = np.asarray(observations, dtype=np.float64).reshape(len(observations), self.out_dim)
        if not len(x) or not np.isfinite(x).all():
            raise ValueError(f"encoder 'standardize': {len(x)} observations to fit, "
                             "expected some, all finite")
        mean, std = x.mean(0), x.std(0)
        std[std < self.MIN_STD] = 1.0
        if keep is not None:
            mean[keep], std[keep] = 0.0, 1.0
        self.mean.copy_(torch.from_numpy(mean))
        self.std.copy_(torch.from_numpy(std))

    def forward(self, obs: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Standardised, flattened state (`generator` unused: no augmentation)."""
        return (super().forward(obs) - self.mean) / self.std


@register("standardize")
def standardize(observation_space: spaces.Space,
                generator: torch.Generator | None = None) -> Encoder:
    """State observations standardised by the training data's statistics (`Standardize`)."""
    return Standardize(identity(observation_space).shape)


# ---------------------------------------------------------------------------------- images


def random_shift(images: Tensor, pad: int, generator: torch.Generator) -> Tensor:
    """DrQ's random shift: pad every image by `pad` pixels (edges repeated), crop back at random.

    DrQ (Kostrikov et al. 2020, Sec. 3; DrQ-v2, Yarats et al. 2021): ``ReplicationPad2d(pad)``
    then a random (H, W) crop, i.e. each image moved by an integer in [-pad, pad] along each
    axis, the border pixels repeated. Done here by clamped indexing of the (B, H, W, C) batch in
    any dtype (uint8 frames stay uint8; no padded copy). The offsets, (B, 2) uniform integers,
    come from `generator` (a CPU generator; the indices are moved to the images' device).
    """
    b, h, w = images.shape[:3]
    offset = torch.randint(0, 2 * pad + 1, (b, 2), generator=generator).to(images.device) - pad
    rows = (torch.arange(h, device=images.device) + offset[:, :1]).clamp_(0, h - 1)  # (B, H)
    cols = (torch.arange(w, device=images.device) + offset[:, 1:]).clamp_(0, w - 1)  # (B, W)
    batch = torch.arange(b, device=images.device)[:, None, None]
    return images[batch, rows[:, :, None], cols[:, None, :]]


class ConvEncoder(Encoder):
    """DrQ's pixel encoder: uint8 (B, H, W, C) -> conv stack -> linear -> LayerNorm -> tanh.

    Args:
        image_shape: (H, W, C) of the frames.
        channels: Channels of every convolution (DrQ: 32).
        layers: Number of 3x3 convolutions; the first has stride 2, the rest 1 (DrQ: 4).
        features: Output size (DrQ: ``feature_dim`` 50).
        pad: Random-shift padding in pixels (DrQ: 4, for 84x84 frames; kept for 64x64).
        generator: Draws the initial weights (DrQ-v2's ``weight_init``: orthogonal, ReLU gain
            for the convolutions, zero biases); None: torch's global generator.
    """

    augmented = True

    def __init__(self, image_shape: tuple[int, int, int], channels: int = 32, layers: int = 4,
                 features: int = 50, pad: int = 4, generator: torch.Generator | None = None):
        super().__init__()
        h, w, c = image_shape
        self.image_shape, self.pad, self.out_dim = tuple(image_shape), pad, features
        convs: list[nn.Module] = []
        for i in range(layers):
            stride = 2 if i == 0 else 1
            convs += [nn.Conv2d(c if i == 0 else channels, channels, 3, stride=stride), nn.ReLU()]
            h, w = (h - 3) // stride + 1, (w - 3) // stride + 1
        self.convs = nn.Sequential(*convs)
        self.head = nn.Linear(channels * h * w, features)
        self.norm = nn.LayerNorm(features)
        relu_gain = nn.init.calculate_gain("relu")
        with torch.no_grad():
            for m in self.modules():
                if isinstance(m, nn.Conv2d | nn.Linear):
                    gain = relu_gain if isinstance(m, nn.Conv2d) else 1.0
                    nn.init.orthogonal_(m.weight, gain, generator=generator)
                    m.bias.zero_()

    def forward(self, obs: Tensor | Mapping[str, Tensor],
                generator: torch.Generator | None = None) -> Tensor:
        """Features (B, features) of the batch's frames, randomly shifted when given `generator`.

        ``obs`` is an image observation batch (its `benchmark.agent.IMAGE_KEY` entry is read) or
        a (B, H, W, C) frame tensor; uint8 frames are scaled to [0, 1] here.
        """
        x = obs[IMAGE_KEY] if isinstance(obs, Mapping) else obs
        if generator is not None:
            x = random_shift(x, self.pad, generator)
        x = x.permute(0, 3, 1, 2)
        x = x.float().div_(255.0) if x.dtype == torch.uint8 else x.float()
        return torch.tanh(self.norm(self.head(self.convs(x).flatten(1))))


def _image_space(observation_space: spaces.Space, name: str) -> spaces.Box:
    if isinstance(observation_space, spaces.Dict) and IMAGE_KEY in observation_space.spaces:
        observation_space = observation_space[IMAGE_KEY]
    if not (isinstance(observation_space, spaces.Box) and has_images(observation_space)):
        raise ValueError(f"encoder {name!r} reads images (a uint8 (H, W, C) Box, or the "
                         f"{IMAGE_KEY!r} entry of a Dict), got {observation_space}: use "
                         f"'identity' for state observations")
    return observation_space


@register("conv", images=True)
def conv(observation_space: spaces.Space, generator: torch.Generator | None = None) -> Encoder:
    """DrQ's convolutional encoder (`ConvEncoder`) on the frames of an image observation."""
    return ConvEncoder(_image_space(observation_space, "conv").shape, generator=generator)
