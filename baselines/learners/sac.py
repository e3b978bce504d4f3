"""Soft Actor-Critic (SAC) for online training: the learner of the AntMaze goal reacher.

Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and Applications" (arXiv:1812.05905), Alg. 1
with the automatic entropy adjustment of Sec. 5 (Eq. 18). Per critic e, for a batch from the
replay buffer:

    y      = r + gamma (1 - d) (min_e' Qtgt_e'(s', a') - alpha log pi(a'|s')),  a' ~ pi(s')
    L_e    = E[(Q_e(s, a) - y)^2]                                             (Eq. 5)
    actor  = E[alpha log pi(a~|s) - min_e Q_e(s, a~)],  a~ ~ pi(s)            (Eq. 7, reparam.)
    alpha  = E[-log alpha (log pi(a~|s) + target_entropy)]                   (Eq. 18, on log alpha)

It is CQL's actor-critic core without the conservative term (`baselines.learners.cql.ActorCritic`:
the batched critic ensemble and its Polyak target, the tanh-Gaussian actor, one fused Adam, the
learner's own generators, ``act`` and the state dicts), with SAC's entropy term in the backup,
which the CQL learner leaves out (CQL repo ``backup_entropy=False``). Same fast paths, one
implementation of the networks.

Deviations from the paper, none of which changes the objective: the losses are summed into one
backward from the pre-step parameters (each reaches only its own parameters, by detaching), where
the paper steps critic, actor and alpha in turn; no 1/2 in front of the squared TD error (rlkit's
``MSELoss``, as our CQL); log pi of the tanh sample in the exact, stable form of
`baselines.learners.cql.tanh_gaussian_sample`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch
from gymnasium import spaces
from torch import Tensor, nn

from baselines.learners import cql
from baselines.learners.cql import ActorCritic, tanh_gaussian_sample


@dataclass(frozen=True)
class Config:
    """SAC hyperparameters. Defaults: Haarnoja et al. 2018 (arXiv:1812.05905), Table 1."""

    hidden_dims: tuple[int, ...] = (256, 256)
    """Hidden sizes of actor and critics: two layers of 256 (Table 1; also rlkit's default, with
    which D4RL trained its AntMaze goal reacher)."""
    discount: float = 0.99
    """Discount factor gamma (Table 1)."""
    critic_lr: float = 3e-4
    """Q-function learning rate (Table 1, Adam)."""
    actor_lr: float = 3e-4
    """Policy learning rate (Table 1, Adam)."""
    alpha_lr: float = 3e-4
    """Learning rate of log alpha (Table 1: one learning rate for every network and alpha)."""
    num_critics: int = 2
    """Number of Q-functions; the min is used for backup and policy update (Sec. 5, clipped
    double Q)."""
    tau: float = 0.005
    """Target smoothing coefficient (Table 1), one target update per gradient step."""
    initial_entropy_coef: float = 1.0
    """alpha before tuning (rlkit and stable-baselines3 start log alpha at 0)."""
    target_entropy: float | None = None
    """Target entropy of the alpha loss; None means -|A| (Sec. 5, Table 1: -dim(A))."""
    log_std_min: float = -20.0
    """Lower clamp of the actor's log std (rlkit TanhGaussianPolicy LOG_SIG_MIN)."""
    log_std_max: float = 2.0
    """Upper clamp of the actor's log std (rlkit TanhGaussianPolicy LOG_SIG_MAX)."""
    critic_matmul_dtype: str = "float32"
    """Implementation choice, not from the paper: as `baselines.learners.cql.Config`'s field
    ("float32" or "bfloat16")."""


class SAC(ActorCritic):
    """SAC learner on state observations: ``update(batch) -> dict[str, float]``, ``act``, state.

    Args:
        observation_space: A flat state Box, or its size.
        act_dim: Action size; actions live in [-1, 1]^act_dim.
        config: Hyperparameters (defaults: the paper's).
        seed: Seeds parameter init and every sample the learner draws (`ActorCritic`).
        device: torch device of parameters and batches.
    """

    def __init__(self, observation_space: spaces.Space | int, act_dim: int,
                 config: Config = Config(), seed: int = 0, device: str | torch.device = "cpu"):
        c = config
        device = torch.device(device)
        self.log_alpha = nn.Parameter(
            torch.tensor(math.log(c.initial_entropy_coef), device=device))
        self.target_entropy = -float(act_dim) if c.target_entropy is None else c.target_entropy
        # The core reads its network and optimizer settings from a CQL config; SAC's own config
        # is the one saved in (and checked against) the state dict.
        core = cql.Config(
            encoder="identity", hidden_dims=c.hidden_dims, discount=c.discount,
            critic_lr=c.critic_lr, actor_lr=c.actor_lr, num_critics=c.num_critics, tau=c.tau,
            cql_alpha=0.0, log_std_min=c.log_std_min, log_std_max=c.log_std_max,
            critic_matmul_dtype=c.critic_matmul_dtype)
        super().__init__(observation_space, act_dim, core, seed, device,
                         [{"params": [self.log_alpha], "lr": c.alpha_lr}], config=c)

    def losses(self, obs: Tensor, actions: Tensor, rewards: Tensor, next_obs: Tensor,
               terminated: Tensor, eps: Tensor, next_eps: Tensor
               ) -> tuple[Tensor, dict[str, Tensor]]:
        """Critic + actor + alpha loss of one update, from the pre-step parameters.

        ``eps``/``next_eps`` (B, |A|) are the standard normal noise of a~ ~ pi(s), a' ~ pi(s').
        """
        c = self.config
        alpha = self.log_alpha.detach().exp()
        with torch.no_grad():
            a_next, logp_next = tanh_gaussian_sample(*self.actor(next_obs), next_eps)
            q_next = self.target_critic(next_obs, a_next.unsqueeze(1)).amin(0).squeeze(-1)
            target = rewards + c.discount * (1.0 - terminated) * (q_next - alpha * logp_next)
        q = self.critic(obs, actions.unsqueeze(1)).squeeze(-1)  # (E, B)
        critic_loss = (q - target).square().mean(-1).sum()

        mean, log_std = self.actor(obs)
        a_new, logp = tanh_gaussian_sample(mean, log_std, eps)
        q_new = self.critic(obs, a_new.unsqueeze(1), detach=True).amin(0).squeeze(-1)
        actor_loss = (alpha * logp - q_new).mean()
        alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()

        info = {
            "critic/loss": critic_loss.detach(),
            "critic/q_mean": q.detach().mean(),
            "critic/target_mean": target.mean(),
            "actor/loss": actor_loss.detach(),
            "actor/entropy": -logp.detach().mean(),
            "actor/log_std_mean": log_std.detach().mean(),
            "alpha/entropy_coef": alpha,
            "alpha/loss": alpha_loss.detach(),
        }
        return critic_loss + actor_loss + alpha_loss, info

    def update(self, batch: dict[str, Any]) -> dict[str, float]:
        """One gradient step on critics, actor and alpha, then the target update.

        Args:
            batch: ``observations`` (B, d), ``actions`` (B, |A|) in [-1, 1], ``rewards`` (B,),
                ``next_observations`` (B, d), ``terminated`` (B,), as arrays or tensors.

        Returns:
            Namespaced floats (``critic/...``, ``actor/...``, ``alpha/...``).
        """
        obs = self.encode(batch["observations"])
        next_obs = self.encode(batch["next_observations"])
        b = obs.shape[0]

        def column(key: str) -> Tensor:
            return torch.as_tensor(batch[key], device=self.device).reshape(b).to(obs.dtype)

        actions = torch.as_tensor(batch["actions"], device=self.device).to(obs.dtype)
        g = self._generator
        eps = torch.randn(b, self.act_dim, generator=g).to(self.device)
        next_eps = torch.randn(b, self.act_dim, generator=g).to(self.device)
        return self.step(obs, actions, column("rewards"), next_obs, column("terminated"),
                         eps, next_eps)

    def state_dict(self) -> dict[str, Any]:
        """The core's state and the entropy coefficient."""
        return super().state_dict() | {"log_alpha": self.log_alpha.detach().clone()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what ``state_dict`` returned (the config must match)."""
        super().load_state_dict(state)
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
