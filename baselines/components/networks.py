"""The network pieces every baseline builds from: one MLP builder and one action scaler.

`mlp` is the ReLU MLP of BC's policy, CQL's and RCE's actor and the learned reward classifiers
(and, with swish, ACL's state embedder);
`ActionScaler` maps between an env's action Box and the [-1, 1]^|A| that tanh policies produce.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeVar

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from torch import Tensor, nn

ArrayOrTensor = TypeVar("ArrayOrTensor", np.ndarray, Tensor)


ACTIVATIONS = {"relu": F.relu, "swish": F.silu}
"""The hidden activations an `MLP` takes, by name (swish: ACL's state embedder)."""


class MLP(nn.Module):
    """``Linear -> ReLU -> ... -> Linear`` (no activation after the last layer).

    Args:
        sizes: Input size, hidden sizes, output size.
        generator: Draw the initial weights from this generator (nn.Linear's default
            distribution, U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weight and bias), so the init is
            seeded by the learner and not by torch's global RNG; None keeps nn.Linear's own init.
        activation: The hidden layers' activation, a name in `ACTIVATIONS`.
    """

    def __init__(self, sizes: Sequence[int], generator: torch.Generator | None = None,
                 activation: str = "relu"):
        super().__init__()
        if len(sizes) < 2:
            raise ValueError(f"an MLP needs an input and an output size, got {list(sizes)}")
        if activation not in ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; expected one of "
                             f"{sorted(ACTIVATIONS)}")
        self.activation = ACTIVATIONS[activation]
        pairs = zip(sizes[:-1], sizes[1:], strict=True)
        self.layers = nn.ModuleList(nn.Linear(i, o) for i, o in pairs)
        if generator is not None:
            for layer in self.layers:  # re-draw nn.Linear's default init from `generator`
                bound = 1.0 / math.sqrt(layer.in_features)
                with torch.no_grad():
                    layer.weight.uniform_(-bound, bound, generator=generator)
                    layer.bias.uniform_(-bound, bound, generator=generator)

    def forward(self, x: Tensor) -> Tensor:
        """The MLP's output for inputs (..., sizes[0])."""
        for layer in self.layers[:-1]:
            x = self.activation(layer(x))
        return self.layers[-1](x)


def mlp(sizes: Sequence[int], generator: torch.Generator | None = None,
        activation: str = "relu") -> MLP:
    """A ReLU (or `activation`) `MLP` with a linear last layer (see `MLP`)."""
    return MLP(sizes, generator, activation)


class ActionScaler:
    """Affine map between an action Box [low, high] and the learner's [-1, 1]^|A|.

    ``scale = (high - low) / 2`` and ``offset = (high + low) / 2``; for the [-1, 1] boxes of
    door/drawer and multimodal it is the identity, and `to_unit` then returns its input unchanged.

    Args:
        action_space: A bounded Box.
    """

    def __init__(self, action_space: spaces.Box):
        low = np.asarray(action_space.low, np.float32)
        high = np.asarray(action_space.high, np.float32)
        if not (np.isfinite(low).all() and np.isfinite(high).all()):
            raise ValueError("tanh policies need a bounded action Box (finite low and high)")
        self.scale, self.offset = (high - low) / 2, (high + low) / 2
        self.identity = bool(np.all(self.scale == 1) and np.all(self.offset == 0))

    def to_unit(self, actions: np.ndarray) -> np.ndarray:
        """Env actions -> [-1, 1] (dataset actions, before a learner sees them)."""
        if self.identity:
            return actions
        return (actions - self.offset) / self.scale

    def to_env(self, actions: ArrayOrTensor) -> ArrayOrTensor:
        """[-1, 1] -> env actions, for numpy arrays or tensors (on the tensor's device)."""
        if isinstance(actions, Tensor):
            scale = torch.as_tensor(self.scale, device=actions.device)
            offset = torch.as_tensor(self.offset, device=actions.device)
            return actions * scale + offset
        return (actions * self.scale + self.offset).astype(np.float32)
