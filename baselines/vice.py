"""VICE (offline, with CQL): a success classifier's probability is the reward of all data.

Data-sharing paper, Sec. 5: VICE (Fu et al. 2018) "learns a reward classifier from the labeled data
and then annotates the unlabeled data", adapted to multi-task offline RL "by extracting
transitions with reward labels equal to 1 and treating these datapoints as positives", with CQL as
the offline learner. A task-conditioned classifier D(s', i) is trained with BCE, positives = task
i's reward-1 rows, negatives = every other row of the data relabeled to i (half of each per
batch); then every row (own and shared) gets reward D(s', i).

    reward source: LearnedClassifier("success", relabel_own=True)   sharing rule: ShareAll

Deviations: offline, so the classifier is not retrained against policy samples as in online VICE;
it is trained once, 1000 Adam steps, lr 3e-4, batch 256 (ORIL's reward classifier, example-based
paper App. B) when the agent is built, NOT counted as training steps, then frozen; reward = D (not
log D); the classifier reads s'; half own, half shared rows per task block.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import LearnedClassifier
from baselines.components.sharing import ShareAll
from baselines.learners.multitask import ClassifierSharingConfig, MultiTaskCQL
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config(ClassifierSharingConfig):
    """VICE hyperparameters."""


@method(name="vice", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a VICE agent (trains its classifier here)."""
    source = LearnedClassifier("success", relabel_own=True, config=config.classifier)
    return MultiTaskCQL(spec, source, ShareAll(config.shared_fraction), config.cql,
                        config.batch_size)
