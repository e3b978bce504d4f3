"""An outside method for tests: BC whose losses turn NaN after a few updates, then acts NaN.

Plugged in as ``diverging_method:make`` (this directory on sys.path), never registered.
"""

import dataclasses

import numpy as np

from baselines import bc
from benchmark.agent import method


@dataclasses.dataclass(frozen=True)
class Config(bc.Config):
    diverge_after: int = 15


class DivergingBC(bc.BCAgent):
    updates = 0

    def update(self, batch):
        self.updates += 1
        info = super().update(batch)
        if self.updates > self.config.diverge_after:
            return {k: float("nan") for k in info} | {"critic/q_mean": float("inf")}
        return info

    def act(self, observation, task):
        if self.updates > self.config.diverge_after:
            return np.full(2, np.nan, np.float32)
        return super().act(observation, task)


@method(name="diverging-bc", config=Config, view="unlabeled")
def make(config, spec):
    return DivergingBC(config, spec)
