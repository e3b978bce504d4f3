"""RCE (offline, multi-task): recursive classification of success examples, with a CQL term.

Data-sharing paper, Sec. 5 and Table 1 row "RCE": RCE (Eysenbach et al. 2021) represents the
Q-function as a classifier and learns the reward of unlabeled data implicitly; adapted to
multi-task offline RL "by extracting transitions with reward labels equal to 1 and treating these
datapoints as positives" and "to the offline setting using CQL". Learner and equations:
`baselines.learners.rce` (classifier critics, n-step target, y = gamma w / (gamma w + 1), BCE
weights 1 + gamma w and 1 - gamma, CQL(H) gap on the logits).

    success examples: s' of task i's reward-1 rows    replay: task-balanced, half shared (relabeled)

Deviations: the conservative term's form is ours (the paper does not give it); replay rows of
other tasks are shared (RCE needs no rewards for them), half own / half shared per task block.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.learners.rce import Config as RCEConfig
from baselines.learners.rce import MultiTaskRCE
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config:
    """RCE hyperparameters."""

    batch_size: int = 256
    """Replay rows per update, split evenly over tasks (RCE and App. B.2: 256); as many success
    examples again."""
    shared_fraction: float = 0.5
    """Share of each task's replay rows shared from other tasks (our decision)."""
    rce: RCEConfig = RCEConfig()
    """RCE learner settings: ``n_step`` 10 and ``entropy_coef`` 1e-4 (RCE), and ``cql``, the
    shared actor-critic settings (lr 3e-4, gamma 0.99, tau 0.005 of RCE; CQL alpha 0.1 of App. B.2
    on the logits; baselines/learners/rce.py)."""


@method(name="rce", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskRCE:
    """Build an offline multi-task RCE agent."""
    return MultiTaskRCE(spec, config.rce, config.batch_size, config.shared_fraction)
