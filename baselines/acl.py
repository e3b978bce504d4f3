"""ACL: the unlabeled data pretrain a state representation instead of being shared; then CQL.

Data-sharing paper, Sec. 5, question (4) and Table 4: ACL (Yang and Nachum 2021) "performs
representation learning on the offline dataset and trains the policy on top of the
representation", "the version of ACL without inputting reward labels", as an alternative to
sharing the unlabeled data. The representation is pretrained on every task's rows (states and
actions, no rewards; `baselines.components.representation`), frozen; then No Sharing's
multi-task CQL (each task its own labeled rows) learns on ``[embedding(s), task indicator]``.

    representation: ACL (pretrained, frozen)   reward source: OwnRewards   sharing rule: NoSharing

Decisions: the downstream learner is the CQL of the other data-sharing baselines (the paper
names none for ACL; the authors' code pairs it with BRAC or BC), so Table 4 compares data use
alone; the pretraining runs on the whole dataset before the first batch (a resumed run loads its
result instead) and is not counted as training steps (as the authors' ``embed_pretraining_steps``
precede the downstream updates).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines import CONFIGS
from baselines.components.representation import ACLConfig, pretrain_acl, untrained_embedding
from baselines.components.rewards import OwnRewards
from baselines.components.sharing import NoSharing
from baselines.learners.multitask import AgentConfig, MultiTaskCQL
from benchmark.agent import AgentSpec, method
from benchmark.tasks import domain_of, has_task_indicator, task_indicator


@dataclass(frozen=True)
class Config(AgentConfig):
    """ACL hyperparameters: the pretraining's, then No Sharing's CQL."""

    representation: ACLConfig = ACLConfig()
    """ACL pretraining (rl_repr: windows of 8, embedding 256, 200k steps, Adam 1e-4)."""


class ACLAgent(MultiTaskCQL):
    """No Sharing's agent on the pretrained embedding.

    The pretraining runs before the first batch is drawn, not when the agent is built: a run
    resumed from a checkpoint loads the trained embedding with the rest of the agent instead of
    pretraining again (minutes at the cpu profile, hours at the paper's). It draws only from its
    own generator (seed + 3; the learner's are seed .. seed + 2) and leaves the global RNG as it
    was, so when it runs changes nothing. Updates also report its scalars (``acl/loss_final``,
    ``acl/accuracy``), so every result says how far the pretraining got.
    """

    def __init__(self, spec: AgentSpec, config: Config):
        domain = domain_of(spec.suite)
        indicator = task_indicator(domain).slice if has_task_indicator(domain) else None
        self._pretrain = functools.partial(
            pretrain_acl, spec.data, spec.observation_space, spec.action_space,
            config.representation, config.cql.encoder, indicator, seed=spec.seed + 3,
            device=spec.device)
        embedding = untrained_embedding(spec.observation_space, config.representation,
                                        config.cql.encoder, indicator)
        super().__init__(spec, OwnRewards(), NoSharing(), config.cql, config.batch_size,
                         encoder=embedding)
        self.pretraining: dict[str, float] | None = None

    def pretrained(self) -> dict[str, float]:
        """Pretrain the embedding unless it is (or was loaded); its scalars."""
        if self.pretraining is None:
            trained, self.pretraining = self._pretrain()
            self.learner.encoder.load_state_dict(trained.state_dict())
        return self.pretraining

    def sample(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """No Sharing's batch (the first call pretrains the embedding)."""
        self.pretrained()
        return super().sample(rng)

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One No Sharing CQL step on the frozen embedding."""
        return {**super().update(batch), **self.pretrained()}

    def act(self, observation: Any, task: str) -> np.ndarray:
        """No Sharing's action on the (pretrained) embedding."""
        self.pretrained()
        return super().act(observation, task)

    def state_dict(self) -> dict[str, Any]:
        """No Sharing's state (the embedding is the learner's encoder) and the pretraining's."""
        return {**super().state_dict(), "pretraining": dict(self.pretrained())}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict` (the trained embedding with it: no pretraining again)."""
        super().load_state_dict(state)
        self.pretraining = dict(state["pretraining"])


@method(name="acl", config=Config, view="labeled", configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> ACLAgent:
    """Build an ACL agent (its representation pretrains before the first batch)."""
    return ACLAgent(spec, config)
