"""Behavioural cloning (BC), the example-based paper's baseline (Table 1, row "BC").

BC regresses the dataset's actions from its observations, ignoring rewards and success examples:
in multimodal Meta-World it therefore imitates the mixture of all five tasks, which is why the paper
reports it near zero ("unable to determine which task ... it is supposed to perform", Sec. 5.1).
In door/drawer the observation carries the one-hot task id, so the same network is task-conditioned.

The paper gives no BC details beyond the shared settings of App. B.2. Decisions (deviations):
a deterministic tanh-squashed MLP trained with mean squared error; 2 x 256 hidden units (ReLU);
observations go through the ``encoder`` (``identity``: state only; ``conv`` on images, the paper
profile, baselines/configs/multimodal-paper.toml: DrQ's encoder trained by the BC loss, its
training batches randomly shifted from the agent's own generator, never at ``act``).

Paper defaults: lr 3e-4 and batch 256 (App. B.2, shared by all methods).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from baselines import CONFIGS
from baselines.components.encoders import as_tensors, make_encoder, one_observation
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
    """Observation encoder, by name (`baselines.components.encoders`; not from a paper):
    ``identity`` for state, ``conv`` for images."""


class BCAgent:
    """A deterministic policy pi(s) = tanh(MLP(s)) rescaled to the action box."""

    def __init__(self, config: Config, spec: AgentSpec) -> None:
        self.config, self.data, self.images = config, spec.data, spec.images
        self.observation_space = spec.observation_space
        self.device = torch.device(spec.device)
        self.encoder = make_encoder(config.encoder, spec.observation_space).to(self.device)
        self.policy = mlp([self.encoder.out_dim, *config.hidden,
                           spec.action_space.shape[0]]).to(self.device)
        params = [*self.encoder.parameters(), *self.policy.parameters()]
        self.optimizer = torch.optim.Adam(params, lr=config.lr)
        self.actions = ActionScaler(spec.action_space)
        # The random shifts of an image encoder's training batches (state: none, nothing drawn).
        self.generator = (torch.Generator().manual_seed(spec.seed + 1)
                          if self.encoder.augmented else None)

    def _pi(self, obs: Any, generator: torch.Generator | None = None) -> torch.Tensor:
        return self.actions.to_env(torch.tanh(self.policy(self.encoder(obs, generator))))

    def sample(self, rng: np.random.Generator) -> dict[str, Any]:
        """A uniform batch of transitions (with their frames on an image run)."""
        return sample_transitions(self.data, rng, self.config.batch_size, images=self.images)

    def loss(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        """Mean squared error between pi(s) and the dataset action (s augmented on images)."""
        obs = as_tensors(batch["observations"], device=self.device)
        act = torch.as_tensor(batch["actions"], device=self.device)
        loss = ((self._pi(obs, self.generator) - act) ** 2).sum(-1).mean()
        return loss, {"actor/bc_mse": loss.item()}

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One Adam step on the BC loss."""
        loss, info = self.loss(batch)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return info

    def act(self, observation: Any, task: str) -> np.ndarray:
        """The deterministic action pi(s) (never augmented)."""
        obs, _ = one_observation(observation, self.observation_space)
        with torch.no_grad():
            return self._pi(as_tensors(obs, device=self.device))[0].cpu().numpy()

    def state_dict(self) -> dict[str, Any]:
        """Encoder and policy weights, optimizer state (and the augmentation generator's)."""
        state = {"encoder": self.encoder.state_dict(), "policy": self.policy.state_dict(),
                 "optimizer": self.optimizer.state_dict()}
        if self.generator is not None:
            state["generator"] = self.generator.get_state()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore encoder and policy weights, optimizer state (and the generator's)."""
        self.encoder.load_state_dict(state["encoder"])
        self.policy.load_state_dict(state["policy"])
        self.optimizer.load_state_dict(state["optimizer"])
        if self.generator is not None:
            self.generator.set_state(state["generator"])


@method(name="bc", config=Config, view="unlabeled", configs=CONFIGS, task_agnostic=True)
def make(config: Config, spec: AgentSpec) -> BCAgent:
    """Build a BC agent."""
    return BCAgent(config, spec)
