"""CDS (ORACLE), conservative data sharing with TRUE-reward relabeling (Yu et al. 2021).

Data-sharing paper, Sec. 3, Eq. 1-3 and Table 3 column "CDS (oracle)": shared rows are relabeled
with the true reward of the target task (view ``oracle``, which reward-free methods never see) and
weighted sigma(Delta / tau) with Delta(s, a; j -> i) = Q(s, a, i) - P_k%{Q(s', a', i) : (s', a') ~
D_i} (Eq. 2; the soft weight of Sec. 4.3), applied to critic and actor. CUDS is this with reward 0.

    reward source: TrueRewards (oracle)   sharing rule: ConservativeWeight   (learner: MultiTaskCQL)

Deviations / decisions (k and tau are not given in the papers): k = 50 over the task's own rows
of the batch; tau = running mean (momentum 0.99) of |Delta|; half own, half shared rows per task.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import TrueRewards
from baselines.components.sharing import ConservativeWeight
from baselines.learners.multitask import ConservativeSharingConfig, MultiTaskCQL
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config(ConservativeSharingConfig):
    """CDS hyperparameters."""


@method(name="cds", config=Config, view="oracle", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a CDS (oracle) agent."""
    rule = ConservativeWeight(config.percentile, config.tau_momentum, config.shared_fraction)
    return MultiTaskCQL(spec, TrueRewards(), rule, config.cql, config.batch_size)
