"""d-CQL: CQL with minus the mean distance to a batch of goal examples as the reward.

Example-based paper, Sec. 5 and Table 1 caption: "the normal CQL algorithm except that instead of
using the actual reward labels, the average negative pixel distance between each image and a
batch of goal images is used as the reward" - a naive reward with CQL's conservatism.

    reward source: GoalDistance   sharing rule: Pooled   (learner: MultiTaskCQL)

r(s, a, s') = -(1/G) sum_j ||x(s') - g_j||_2, g_j drawn afresh for every batch from the task's
success examples (the goal examples). Decisions / deviations: Euclidean distance on the next
observation; on an image run (the paper profile) x is the 64x64x3 frame in [0, 1], the same
frames the encoder reads (the success examples' images); at a state profile (cpu, smoke) it is
the 39-d STATE, not pixels; G = 256 (App. B.2's batch size: "a batch"); replay rows uniform over
the whole unlabeled dataset.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import GoalDistance
from baselines.components.sharing import Pooled
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.multitask import MultiTaskCQL, example_observations
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config:
    """d-CQL hyperparameters."""

    batch_size: int = 256
    """Transitions per update (App. B.2)."""
    goal_batch_size: int = 256
    """Goal examples per reward batch (the paper: "a batch of goal images"; size ours, App. B.2's
    batch size)."""
    cql: CQLConfig = CQLConfig()
    """CQL settings (App. B.2: lr 3e-4, gamma 0.99, alpha 0.1, 16 samples, ...)."""


@method(name="d-cql", config=Config, view="unlabeled", success_examples=True, configs=CONFIGS,
        on_states="d-CQL's reward is minus the distance between 39-d states, the paper's "
                  "between 64x64 images")
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a d-CQL agent."""
    source = GoalDistance(example_observations(spec), config.goal_batch_size, pixels=spec.images)
    return MultiTaskCQL(spec, source, Pooled(), config.cql, config.batch_size)
