"""No Sharing: multi-task CQL where every task trains on its own labeled data only.

Data-sharing paper, Sec. 5 ("standard offline RL algorithm applied to the multi-task setting
without sharing data", Table 1 row "No Sharing", numbers taken from CDS, Yu et al. 2021). One
task-conditioned CQL agent (Sec. 3: a single task-conditioned policy), each task's batch block
drawn from D_i with its own reward labels (view ``labeled``).

    reward source: OwnRewards       sharing rule: NoSharing      (learner: MultiTaskCQL)

Deviations: task-balanced batches (batch_size // K rows per task, our decision, see
`baselines.learners.multitask`).
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import OwnRewards
from baselines.components.sharing import NoSharing
from baselines.learners.multitask import AgentConfig, MultiTaskCQL
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config(AgentConfig):
    """No Sharing hyperparameters."""


@method(name="no-sharing", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a No Sharing agent."""
    return MultiTaskCQL(spec, OwnRewards(), NoSharing(), config.cql, config.batch_size)
