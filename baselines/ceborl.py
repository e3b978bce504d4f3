"""CEBORL: conservative example-based offline RL, the example-based paper's method.

Hatch, Yu et al., "Example-Based Offline RL without Rewards", Sec. 4.2, Eq. 10 and 11, Algorithm
1. A classifier critic C(s, a) = sigmoid(f(s, a)) is trained by recursive classification of the
task's success examples S* against the unlabeled data D, plus a conservative term:

    (a) beta (E_{s ~ D, a ~ mu}[C(s, a)] - E_{(s, a) ~ D}[C(s, a)]),   mu uniform on the actions
    (b) (1 - gamma) E_{s ~ S*, a ~ pi(s)}[CE(C(s, a); 1)]
    (c) (1 + gamma w) E_{(s, a, s') ~ D}[CE(C(s, a); gamma w / (gamma w + 1))],  w from the target
        classifier at s' (Eq. 3)
    policy (Eq. 11): max_pi E_{s ~ D, a ~ pi(s)}[C(s, a)]

Terms (b), (c) and the policy step are the example-based RCE's (`baselines.rce_examples`, the
learner `baselines.learners.rce.RCE`); CEBORL is that learner with `CEBORL.conservative`, term (a),
below. The expectation over mu uses ``rce.cql.num_samples`` uniform actions per state (16, App.
B.2's sample count; Eq. 10 has no logsumexp); ``mu`` can add as many actions of the current
policy at s, the expectation of Eq. 9 and of Prop. 2's proof (Eq. 12), where the penalised
actions are pi's.

    learner: RCE + term (a)   replay: Pooled   success examples: the run's set (200, App. B.2)

Decisions / deviations (measured at the cpu profile, seed 0, on door-open to 10k updates and on
plate-slide to 40k; docs/diagnostics/ceborl-multimodal.md):
- beta is not given in the paper. Default 0.03, chosen by a sweep written down before its last
  curves (plate-slide, seed 0, cpu profile, to 40k; the most successes at 31k-40k wins): beta
  0.03 24 of 100 episodes, 0.1 (App. B.2's "alpha in CQL", the earlier default) 0, 0.3 0, 0.1
  with mu uniform alone 0. At 0.1 plate-slide was learned from 12k (72 of 190 episodes at
  12k-30k) and lost from 31k. Term (a) acts on probabilities while the success examples weigh
  1 - gamma = 0.01 (term (b)): at beta 1 term (a) swamps them (the success examples rated 0.36
  against the data's 0.33 on plate-slide at 4k); at 0.1 and below they are rated 0.93-1.00.
  With the one-step target beta 0.1, 1 and 10 all saturate (C ~ 0.99 on every input).
- mu: uniform actions (Eq. 10) AND the current policy's actions at s (Eq. 9, Prop. 2's proof:
  the penalised expectation is pi's), ``rce.cql.num_samples`` of each per state. With uniform
  actions alone the policy's actions are rated above the data's (by 0.07 at 78% of the start
  states of successful door-open episodes), the target at s' inflates and the actor follows the
  extrapolation (3.25 away from the data's actions, of a possible 4); on plate-slide it rated the
  data 0.57-0.76, pi's actions above them at every 10k, and scored 0 of 400 episodes to 40k.
- RCE's public 10-step averaged target (``rce.n_step`` 10), not Eq. 3's one-step one: the
  one-step backup has no finite fixed point once the policy's action at s' is overestimated by
  0.01 in the logit, and saturated (mean w 96 at 5k); the 10-step average bounds the label at
  0.951 (w 5.3 at 5k with beta 1).
- Term (a) is on probabilities C, as written, and averaged per critic (each critic's own term).
- The actor keeps RCE's fixed entropy coefficient 1e-4 (App. B.2: no automatic tuning; Eq. 11
  has none) and its tanh-Gaussian policy.
- Replay rows uniform over the whole unlabeled dataset (no task split: D has no task labels).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import torch
from torch import Tensor

from baselines import CONFIGS
from baselines.components.sharing import Pooled
from baselines.learners.cql import tanh_gaussian_sample
from baselines.learners.rce import RCE, MultiTaskRCE
from baselines.learners.rce import Config as RCEConfig
from baselines.rce_examples import EXAMPLE_BASED_RCE
from benchmark.agent import AgentSpec, method

MU_SOURCES = ("uniform", "policy")
"""Action sources term (a) can penalise, in the order they are sampled."""


@dataclass(frozen=True)
class Config:
    """CEBORL hyperparameters."""

    beta: float = 0.03
    """Weight of the conservative term (a) of Eq. 10 (not in the paper; chosen by a measured
    sweep, see the module docstring)."""
    mu: tuple[str, ...] = ("uniform", "policy")
    """Where term (a)'s penalised actions come from, ``rce.cql.num_samples`` per source and
    state: ``uniform`` (Eq. 10's mu) and/or ``policy`` (a ~ pi(s), Eq. 9 and Prop. 2's
    expectation)."""
    batch_size: int = 256
    """Replay rows per update, and as many success examples (App. B.2: 256)."""
    rce: RCEConfig = EXAMPLE_BASED_RCE
    """Recursive classification settings shared with the example-based RCE (``n_step`` 10, App.
    B.2's gamma, learning rates, critics, tau; ``cql.num_samples`` uniform actions for term (a);
    ``cql.cql_alpha`` must stay 0: beta is CEBORL's conservative weight)."""


class CEBORL(RCE):
    """The RCE learner whose conservative term is Eq. 10 (a).

    Args:
        observation_space: The env's observation space.
        act_dim: Action size.
        config: RCE learner settings (``cql.cql_alpha`` 0).
        seed: Seeds the learner.
        beta: Weight of term (a).
        mu: Term (a)'s action sources, out of `MU_SOURCES`.
        device: torch device of parameters and batches.
    """

    def __init__(self, observation_space: Any, act_dim: int, config: RCEConfig, seed: int,
                 beta: float, mu: tuple[str, ...], device: str | torch.device = "cpu"):
        if config.cql.cql_alpha != 0.0:
            raise ValueError("CEBORL's conservative weight is beta; leave rce.cql.cql_alpha at 0")
        if beta < 0.0:
            raise ValueError(f"beta must be >= 0, got {beta}")
        unknown = sorted(set(mu) - set(MU_SOURCES))
        if not mu or unknown or len(set(mu)) != len(mu):
            raise ValueError(f"mu must be distinct sources out of {MU_SOURCES}, got {list(mu)}")
        super().__init__(observation_space, act_dim, config, seed, device)
        self.beta = beta
        self.mu = tuple(mu)

    def conservative(self, obs: Tensor, actions: Tensor, pi_obs: tuple[Tensor, Tensor],
                     pi_next: tuple[Tensor, Tensor], noise: dict[str, Tensor]
                     ) -> tuple[Tensor, Tensor, dict[str, Tensor]]:
        """Term (a): beta (mean_j C(s, a_j ~ mu) - C(s, a)) per critic, in one critic pass."""
        sampled = [actions.unsqueeze(1)]
        if "uniform" in self.mu:
            sampled.append(noise["uniform"])
        if "policy" in self.mu:  # pi(s)'s actions as constants: term (a) trains the critic only
            with torch.no_grad():
                mean, log_std = (x.detach().unsqueeze(1) for x in pi_obs)
                sampled.append(tanh_gaussian_sample(mean, log_std, noise["obs_eps"])[0])
        f = self.critic(obs, torch.cat(sampled, dim=1))
        c = torch.sigmoid(f)  # (E, B, 1 + N * |mu|)
        n = noise["uniform"].shape[1]
        means = {src: c[..., 1 + i * n:1 + (i + 1) * n].mean().detach()
                 for i, src in enumerate(x for x in MU_SOURCES if x in self.mu)}
        term = (c[..., 1:].mean(-1) - c[..., 0]).mean(-1)  # (E,)
        return f[..., 0], self.beta * term, {
            **{f"critic/c_{src}_mean": v for src, v in means.items()},
            "critic/conservative_gap": term.mean().detach()}


@method(name="ceborl", config=Config, view="unlabeled", success_examples=True, configs=CONFIGS)
def make(config: Config, spec: AgentSpec) -> MultiTaskRCE:
    """Build a CEBORL agent."""
    return MultiTaskRCE(spec, config.rce, config.batch_size, Pooled.shared_fraction,
                        success_examples=True,
                        learner=functools.partial(CEBORL, beta=config.beta, mu=config.mu))
