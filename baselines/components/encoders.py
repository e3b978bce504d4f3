"""Observation encoders, found by name: the ``encoder`` field of a learner's config.

An encoder turns a batch of observations (B, *shape) into features (B, out_dim) that the actor and
critics read (OGBench's agents find theirs the same way: a dict and an ``encoder`` config field).
Registered here:

- ``identity`` - flattens a state Box; refuses image observations (configure an image encoder).

Image encoders arrive with the example-based methods: a new one is a factory registered with
`register`, and every learner that reads ``config.encoder`` can use it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from gymnasium import spaces
from torch import Tensor, nn


class Encoder(nn.Module):
    """An observation encoder: ``forward(obs (B, *shape)) -> features (B, out_dim)``."""

    out_dim: int
    """Size of the features."""


EncoderFactory = Callable[[spaces.Space], Encoder]
ENCODERS: dict[str, EncoderFactory] = {}


def register(name: str) -> Callable[[EncoderFactory], EncoderFactory]:
    """Register ``factory(observation_space) -> Encoder`` under `name`."""

    def wrap(factory: EncoderFactory) -> EncoderFactory:
        if name in ENCODERS:
            raise ValueError(f"encoder {name!r} is registered twice")
        ENCODERS[name] = factory
        return factory

    return wrap


def make_encoder(name: str, observation_space: spaces.Space) -> Encoder:
    """The encoder `name` for `observation_space`.

    Raises:
        ValueError: No encoder of that name, or the encoder cannot read the space (e.g.
            ``identity`` on image observations).
    """
    try:
        factory = ENCODERS[name]
    except KeyError:
        raise ValueError(f"no encoder {name!r}; registered: {sorted(ENCODERS)}") from None
    return factory(observation_space)


def has_images(space: spaces.Space) -> bool:
    """Whether `space` is, or contains, an image (a uint8 Box of shape (H, W, C))."""
    if isinstance(space, spaces.Dict):
        return any(has_images(s) for s in space.spaces.values())
    if isinstance(space, spaces.Tuple):
        return any(has_images(s) for s in space.spaces)
    return isinstance(space, spaces.Box) and space.dtype == np.uint8 and len(space.shape) == 3


class Flatten(Encoder):
    """The identity on state: (B, *shape) -> (B, prod(shape)), a view, no parameters."""

    def __init__(self, shape: tuple[int, ...]):
        super().__init__()
        self.shape = tuple(shape)
        self.out_dim = math.prod(self.shape)

    def forward(self, obs: Tensor) -> Tensor:
        """Flatten every axis after the batch axis."""
        return obs.reshape(obs.shape[0], self.out_dim)


@register("identity")
def identity(observation_space: spaces.Space) -> Encoder:
    """State observations as they are (flattened); image observations are refused."""
    if has_images(observation_space):
        image_encoders = sorted(set(ENCODERS) - {"identity"})
        choice = (f"one of {image_encoders}" if image_encoders
                  else "an image encoder (none is registered yet; they come with the "
                       "example-based methods)")
        raise ValueError(
            f"encoder 'identity' reads state observations, but the observation space "
            f"{observation_space} holds images: set the method config's `encoder` to {choice}, "
            f"or run a state profile")
    if not isinstance(observation_space, spaces.Box):
        raise ValueError(f"encoder 'identity' needs a Box observation space, got "
                         f"{observation_space}")
    return Flatten(observation_space.shape)
