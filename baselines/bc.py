"""Behavioural cloning (BC), the example-based paper's baseline (Table 1, row "BC").

BC regresses the dataset's actions from its observations, ignoring rewards and success examples:
in multimodal Meta-World it therefore imitates the mixture of all five tasks, which is why the paper
reports it near zero ("unable to determine which task ... it is supposed to perform", Sec. 5.1).
In door/drawer the observation carries the one-hot task id, so the same network is task-conditioned.

The paper gives no BC details beyond the shared settings of App. B.2. Decisions (deviations):
a deterministic tanh-squashed MLP trained with mean squared error; 2 x 256 hidden units (ReLU);
observations go through the ``encoder`` (``identity``: state only; image encoders arrive with the
example-based methods, and an image run asks for one).

Paper defaults: lr 3e-4 and batch 256 (App. B.2, shared by all methods).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from baselines import CONFIGS
from baselines.components.encoders import make_encoder
from baselines.components.networks import ActionScaler, mlp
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
    encoder: str = "identity"
    """Observation encoder, by name (`baselines.components.encoders`; not from a paper)."""


class BCAgent:
    """A deterministic policy pi(s) = tanh(MLP(s)) rescaled to the action box."""

    def __init__(self, config: Config, spec: AgentSpec) -> None:
        self.config, self.data = config, spec.data
        self.encoder = make_encoder(config.encoder, spec.observation_space)
        self.obs_shape = spec.observation_space.shape
        self.policy = mlp([self.encoder.out_dim, *config.hidden, spec.action_space.shape[0]])
        params = [*self.encoder.parameters(), *self.policy.parameters()]
        self.optimizer = torch.optim.Adam(params, lr=config.lr)
        self.actions = ActionScaler(spec.action_space)

    def _pi(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actions.to_env(torch.tanh(self.policy(self.encoder(obs))))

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
        obs = torch.as_tensor(np.asarray(observation, dtype=np.float32))
        with torch.no_grad():
            return self._pi(obs.reshape(1, *self.obs_shape))[0].numpy()

    def state_dict(self) -> dict[str, Any]:
        """Encoder and policy weights and optimizer state."""
        return {"encoder": self.encoder.state_dict(), "policy": self.policy.state_dict(),
                "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore encoder and policy weights and optimizer state."""
        self.encoder.load_state_dict(state["encoder"])
        self.policy.load_state_dict(state["policy"])
        self.optimizer.load_state_dict(state["optimizer"])


@method(name="bc", config=Config, view="unlabeled", configs=CONFIGS, task_agnostic=True)
def make(config: Config, spec: AgentSpec) -> BCAgent:
    """Build a BC agent."""
    return BCAgent(config, spec)
