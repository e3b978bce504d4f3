"""RCE in the example-based setting: recursive classification of success examples, offline.

Example-based paper, Sec. 5 and Table 1 row "RCE": RCE (Eysenbach et al. 2021) "uses a similar
reward learning approach to our method but ... does not penalize out of distribution actions".
It is CEBORL's Eq. 10 without term (a): classifier critics trained on the unlabeled data and the
task's separate success examples,

    (b) (1 - gamma) E_{s ~ S*, a ~ pi(s)}[CE(C(s, a); 1)]
    (c) (1 + gamma w) E_{(s, a, s') ~ D}[CE(C(s, a); gamma w / (gamma w + 1))],
        w = C'/(1 - C'),  C' = min_e Ctgt_e(s', a' ~ pi(s'))    (Eq. 3, the target classifier)

and the policy maximises C(s, pi(s)) (Eq. 11) with RCE's fixed entropy coefficient 1e-4.

    learner: baselines.learners.rce (cql_alpha 0: no conservative term)   replay: Pooled
    success examples: the run's success-example set (200 per task, App. B.2)

Deviations / decisions: RCE's own 10-step averaged target (``n_step`` 10), as CEBORL's, so this
row differs from CEBORL by term (a) alone (the paper compares them "to determine the effect of
conservatism"); Eq. 3's one-step target saturates offline (mean w 65 at 15k on door-open, C ~
0.98 on every input: docs/diagnostics/ceborl-multimodal.md); replay rows uniform over the whole
unlabeled dataset (the method does not know which task collected a row); batches of 256 rows
plus 256 success examples.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.sharing import Pooled
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.rce import Config as RCEConfig
from baselines.learners.rce import MultiTaskRCE
from benchmark.agent import AgentSpec, method

EXAMPLE_BASED_RCE = RCEConfig(cql=CQLConfig(cql_alpha=0.0), n_step=10)
"""The recursive classification of Eq. 10 (b, c): RCE's 10-step target, no CQL gap; the rest App.
B.2 (gamma 0.99, lr 3e-4, 2 critics with min, tau 0.005) and RCE (entropy coefficient 1e-4)."""


@dataclass(frozen=True)
class Config:
    """RCE (example-based) hyperparameters."""

    batch_size: int = 256
    """Replay rows per update, and as many success examples (App. B.2: 256)."""
    rce: RCEConfig = EXAMPLE_BASED_RCE
    """Learner settings (baselines/learners/rce.py): ``n_step`` 10 (RCE), ``cql.cql_alpha`` 0
    (RCE has no conservative term), App. B.2's gamma, learning rates, critics and tau."""


@method(name="rce-examples", config=Config, view="unlabeled", success_examples=True,
        configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskRCE:
    """Build an example-based RCE agent."""
    return MultiTaskRCE(spec, config.rce, config.batch_size, Pooled.shared_fraction,
                        success_examples=True)
