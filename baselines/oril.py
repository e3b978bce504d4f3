"""ORIL in the example-based setting: a success classifier labels every transition, then CQL.

Example-based paper, Sec. 5, Table 1 row "ORIL" and App. B.2; ORIL is Zolna et al. 2020 ("Offline
learning from demonstrations and unlabeled experience"). Used "in the example based setting,
where it learns to discriminate between individual example vs non-example observations": a
reward model D(s) with the task's success examples as positives and the unlabeled data as
negatives (BCE, half of each per batch), trained once, then r(s, a, s') = D(s') for every
transition, and CQL as the offline learner ("instead of Critic-Regulated Regression ... to have a
more direct comparison").

    reward source: LearnedClassifier("examples")   sharing rule: Pooled   (learner: MultiTaskCQL)

Decisions / deviations: plain BCE, not ORIL's positive-unlabeled variant (the paper names no
loss); the classifier reads s' (the reward of a step is success after it) and
is a 2x256 MLP; its 1000 steps run when the agent is built, not counted as training steps; reward
= the probability D (not log D); replay rows uniform over the whole unlabeled dataset. On images
(the paper profile, baselines/configs/multimodal-paper.toml) the classifier reads the frames of s'
through its own ``classifier.encoder`` (``conv``, DrQ's, trained with it and randomly shifted, as
the CQL learner's ``cql.encoder``): it discriminates example images from dataset images.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines import CONFIGS
from baselines.components.rewards import ClassifierConfig, LearnedClassifier
from baselines.components.sharing import Pooled
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.multitask import MultiTaskCQL, example_observations
from benchmark.agent import AgentSpec, method


@dataclass(frozen=True)
class Config:
    """ORIL hyperparameters."""

    batch_size: int = 256
    """Transitions per update (App. B.2)."""
    classifier: ClassifierConfig = ClassifierConfig()
    """Reward classifier: lr 3e-4, 1000 steps, batch 256 (App. B.2, ORIL), 2x256 MLP (ours)."""
    cql: CQLConfig = CQLConfig()
    """CQL settings (App. B.2: lr 3e-4, gamma 0.99, alpha 0.1, 16 samples, ...)."""


@method(name="oril", config=Config, view="unlabeled", success_examples=True, configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskCQL:
    """Build an ORIL agent (trains its reward classifier here)."""
    source = LearnedClassifier("examples", relabel_own=True, config=config.classifier,
                               examples=example_observations(spec),
                               observation_space=spec.observation_space)
    return MultiTaskCQL(spec, source, Pooled(), config.cql, config.batch_size)
