"""Reward Predictor: a supervised reward classifier labels the data shared from other tasks.

Data-sharing paper, Sec. 5 ("learns a classifier that directly predicts the reward using
supervised learning", Table 1 row "Reward Predictor"). A task-conditioned classifier D(s', i) is
trained with BCE on each task's own labeled rows (view ``labeled``); shared rows, relabeled to task
i, get reward D(s', i) in (0, 1); own rows keep their true label. CQL as learner.

    reward source: LearnedClassifier("supervised")   sharing rule: ShareAll   (MultiTaskCQL)

Decisions: the classifier reads s' (door/drawer reward = success after the step); 2x256 MLP;
1000 Adam steps, lr 3e-4, batch 256 (ORIL's reward classifier, example-based paper App. B), all
run once when the agent is built, NOT counted as training steps, then frozen; the soft
probability (not a thresholded label) is the reward; half own, half shared rows per task block.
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
    """Reward Predictor hyperparameters."""


@method(name="reward-predictor", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build a Reward Predictor agent (trains its classifier here)."""
    source = LearnedClassifier("supervised", relabel_own=False, config=config.classifier)
    return MultiTaskCQL(spec, source, ShareAll(config.shared_fraction), config.cql,
                        config.batch_size)
