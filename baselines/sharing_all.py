"""Sharing All (ORACLE): every task's data shared to every task, relabeled with TRUE rewards.

Data-sharing paper, Sec. 3 (D_i^eff = D_i u (u_{j != i} D_{j->i}), after MT-Opt, Kalashnikov et
al. 2021) and Table 3 column "Sharing All (oracle)". It reads the ``oracle`` view (the true
reward of every task for every row), which the reward-free methods never see: an upper reference,
not a competitor.

    reward source: TrueRewards (oracle)   sharing rule: ShareAll   (learner: MultiTaskCQL)

Deviations: each task's batch block is half own rows, half shared rows (our reading of CDS's
equal sampling; the paper gives no ratio).
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import TrueRewards
from baselines.components.sharing import ShareAll
from baselines.learners.multitask import MultiTaskCQL, SharingConfig
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config(SharingConfig):
    """Sharing All hyperparameters."""


@method(name="sharing-all", config=Config, view="oracle", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a Sharing All (oracle) agent."""
    return MultiTaskCQL(spec, TrueRewards(), ShareAll(config.shared_fraction), config.cql,
                        config.batch_size)
