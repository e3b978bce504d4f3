"""UDS, unsupervised data sharing: share every task's data to every task with reward 0.

Data-sharing paper, Sec. 4.1, Eq. 4 and Algorithm 1 (UDS branch): D_i^eff = D_i u
{(s_j, a_j, s'_j, 0) in D_{j->i}, j != i}; own rows keep their label (view ``labeled``), shared
rows are relabeled to task i with reward exactly 0; CQL as learner (Sec. 4.3).

    reward source: ZeroShared    sharing rule: ShareAll      (learner: MultiTaskCQL)

Deviations: each task's batch block is half own rows, half shared rows (our reading of CDS's
equal sampling; the paper gives no ratio).
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import ZeroShared
from baselines.components.sharing import ShareAll
from baselines.learners.multitask import MultiTaskCQL, SharingConfig
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config(SharingConfig):
    """UDS hyperparameters."""


@method(name="uds", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a UDS agent."""
    return MultiTaskCQL(spec, ZeroShared(), ShareAll(config.shared_fraction), config.cql,
                        config.batch_size)
