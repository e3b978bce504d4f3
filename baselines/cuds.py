"""CUDS, conservative unsupervised data sharing: UDS with the CDS sharing weight.

Data-sharing paper, Sec. 4.1 Eq. 5, Sec. 4.3 and Algorithm 1 (CUDS branch): shared rows get
reward 0 (as UDS) and weight w = sigma(Delta / tau), Delta(s, a; j -> i) = Q(s, a, i) -
P_k%{Q(s', a', i) : (s', a') ~ D_i} (Eq. 2), tau from a running average; the weights multiply the
critic and the actor losses (Sec. 4.3).

    reward source: ZeroShared    sharing rule: ConservativeWeight    (learner: MultiTaskCQL)

Deviations / decisions (the paper gives neither k nor tau): k = 50, over the task's own rows of
the batch; tau = running mean (momentum 0.99) of |Delta| (see baselines/components/sharing.py);
Q is min over the two critics at the data action; half own, half shared rows per task block.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import ZeroShared
from baselines.components.sharing import ConservativeWeight
from baselines.learners.multitask import ConservativeSharingConfig, MultiTaskCQL
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config(ConservativeSharingConfig):
    """CUDS hyperparameters."""


@method(name="cuds", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a CUDS agent."""
    rule = ConservativeWeight(config.percentile, config.tau_momentum, config.shared_fraction)
    return MultiTaskCQL(spec, ZeroShared(), rule, config.cql, config.batch_size)
