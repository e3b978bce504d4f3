"""Uniform-random agent: the floor of every table and the smallest example of the interface.

It ignores its data (view ``unlabeled``) and samples actions uniformly from the action space
with its own generator, seeded from the run's seed and saved in `state_dict` so a resumed run
draws the same actions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines import CONFIGS
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config:
    """The random agent has no hyperparameters."""


class RandomAgent:
    """Acts uniformly at random in the action box; `update` does nothing."""

    def __init__(self, spec: AgentSpec) -> None:
        self.low = np.asarray(spec.action_space.low, dtype=np.float32)
        self.high = np.asarray(spec.action_space.high, dtype=np.float32)
        self.rng = np.random.default_rng(spec.seed)

    def sample(self, rng: np.random.Generator) -> None:
        """No data is needed."""
        return None

    def update(self, batch: Any) -> dict[str, float]:
        """Nothing to learn."""
        return {}

    def act(self, observation: Any, task: str) -> np.ndarray:
        """A uniform action."""
        return self.rng.uniform(self.low, self.high).astype(np.float32)

    def state_dict(self) -> dict[str, Any]:
        """The generator state."""
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the generator state."""
        self.rng.bit_generator.state = state["rng"]


@method(name="random", config=Config, view="unlabeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> RandomAgent:
    """Build the random agent."""
    return RandomAgent(spec)
