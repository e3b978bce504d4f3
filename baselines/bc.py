"""Behavioural cloning (BC), the example-based paper's baseline (Table 1, row "BC").

BC regresses the dataset's actions from its observations, ignoring rewards and success examples:
in multimodal Meta-World it therefore imitates the mixture of all five tasks, which is why the paper
reports it near zero ("unable to determine which task ... it is supposed to perform", Sec. 5.1).
In door/drawer the observation carries the one-hot task id, so the same network is task-conditioned.

The paper gives no BC details beyond the shared settings of App. B.2. Decisions (deviations):
a deterministic tanh-squashed MLP trained with mean squared error; 2 x 256 hidden units (ReLU);
state observations only (an image encoder is not implemented yet - image runs raise).

Paper defaults: lr 3e-4 and batch 256 (App. B.2, shared by all methods).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from baselines import CONFIGS
from benchmark.agent import AgentSpec, method, sample_transitions


@dataclass(frozen=True)
class Config:
    """BC hyperparameters."""

    lr: float = 3e-4
    """Adam learning rate (App. B.2: 3e-4 for every network)."""
    batch_size: int = 256
    """Transitions per update (App. B.2)."""
    hidden: tuple[int, ...] = (256, 256)
    """Hidden layer widths (not stated in the paper; our decision)."""


def mlp(sizes: list[int]) -> nn.Sequential:
    """ReLU MLP with a linear last layer."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class BCAgent:
    """A deterministic policy pi(s) = tanh(MLP(s)) rescaled to the action box."""

    def __init__(self, config: Config, spec: AgentSpec) -> None:
        if len(getattr(spec.observation_space, "shape", None) or ()) != 1:
            raise NotImplementedError("BC supports flat state observations only (no images yet)")
        self.config, self.data = config, spec.data
        obs_dim, act_dim = spec.observation_space.shape[0], spec.action_space.shape[0]
        self.policy = mlp([obs_dim, *config.hidden, act_dim])
        self.optimizer = torch.optim.Adam(self.policy.parameters(), lr=config.lr)
        low = torch.as_tensor(spec.action_space.low, dtype=torch.float32)
        high = torch.as_tensor(spec.action_space.high, dtype=torch.float32)
        self.scale, self.offset = (high - low) / 2, (high + low) / 2

    def _pi(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.policy(obs)) * self.scale + self.offset

    def sample(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """A uniform batch of transitions."""
        return sample_transitions(self.data, rng, self.config.batch_size)

    def loss(self, batch: dict[str, np.ndarray]) -> tuple[torch.Tensor, dict[str, float]]:
        """Mean squared error between pi(s) and the dataset action."""
        obs = torch.as_tensor(batch["observations"])
        act = torch.as_tensor(batch["actions"])
        loss = ((self._pi(obs) - act) ** 2).sum(-1).mean()
        return loss, {"actor/bc_mse": loss.item()}

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One Adam step on the BC loss."""
        loss, info = self.loss(batch)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return info

    def act(self, observation: Any, task: str) -> np.ndarray:
        """The deterministic action pi(s)."""
        obs = torch.as_tensor(np.asarray(observation, dtype=np.float32))[None]
        with torch.no_grad():
            return self._pi(obs)[0].numpy()

    def state_dict(self) -> dict[str, Any]:
        """Policy weights and optimizer state."""
        return {"policy": self.policy.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore policy weights and optimizer state."""
        self.policy.load_state_dict(state["policy"])
        self.optimizer.load_state_dict(state["optimizer"])


@method(name="bc", config=Config, view="unlabeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> BCAgent:
    """Build a BC agent."""
    return BCAgent(config, spec)
