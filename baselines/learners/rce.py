"""Recursive classification of examples (RCE), adapted to offline data with a CQL term.

Eysenbach et al. 2021, "Replacing Rewards with Examples" (reference: google-research
rce/rce_agent.py). Classifier critics C_e(s, a) = sigmoid(f_e(s, a)), two of
them (min for targets and actor); with n-step window n, per replay row (s, a, s', s_{t+n}):

    C'  = (min_e Ctgt_e(s', a'~pi(s')) + gamma^n min_e Ctgt_e(s_{t+n}, a''~pi(s_{t+n}))) / 2
    w   = C' / (1 - C'),    y = gamma w / (gamma w + 1)
    L_e = mean over [success examples s*, replay rows] of
          (1 - gamma) BCE(f_e(s*, a*~pi(s*)), 1)   and   (1 + gamma w) BCE(f_e(s, a), y)
        + alpha * mean_rows( T logsumexp_j[(f_e(s, a_j) - log q(a_j)) / T] - f_e(s, a) )
    actor = mean( ent_coef log pi(a~|s) - min_e C_e(s, a~) )

The last critic term is the offline adaptation: the data-sharing paper trains RCE "but adapt[s]
[it] to the offline setting using CQL" (Sec. 5) without saying how; we add CQL(H)'s conservative
gap (the same sampled actions as `baselines.learners.cql`: N uniform, N ~ pi(s), N ~ pi(s')) on
the classifier LOGITS f = log(C / (1 - C)) = log w, the quantity RCE treats as a (log) value.
It is one method, `RCE.conservative`: with ``cql_alpha`` 0 there is none (the critics then see
only the data actions), and a learner with another conservative term (CEBORL's Eq. 10 (a),
`baselines.ceborl`) overrides that method alone.

With ``n_step`` 1 the target is the one-step C' = min_e Ctgt_e(s', a'~pi(s')) of the example-based
paper (Eq. 3 and 10: w "at the next time step"); RCE's average with the n-step term needs n >= 2.

The learner is the conservative actor-critic core of `baselines.learners.cql` (`ActorCritic`):
the same encoder slot, batched critic ensemble, tanh-Gaussian actor, fused Adam, bfloat16 critic
path (``cql.critic_matmul_dtype``), optional torch.compile and device handling; only the losses
are RCE's. Its config nests CQL's (``cql``: networks, optimizer, discount, tau, conservative
term) and adds RCE's own ``n_step`` and ``entropy_coef``.

Deviations from the reference: no termination handling (door/drawer never terminates; a
terminated row would still bootstrap, and a row into a failure state, `benchmark.envs.Domain`
``failure``, is not made absorbing as the CQL learner's are: the classifier's targets are
bounded in [0, 1]); the success-example half and the replay half are weighted
as in rce_agent.py but averaged over both halves together; the networks are the CQL learner's
(batched critic ensemble, tanh-Gaussian actor, nn.Linear-default init); one Adam, fused where
torch has it (the reference: separate Adams, which update the same way per element).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from torch import Tensor

from baselines.components.encoders import as_tensors
from baselines.components.networks import ActionScaler
from baselines.learners.cql import (
    LOG_HALF,
    ActorCritic,
    tanh_gaussian_sample,
)
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.multitask import (
    TaskBalancedSampler,
    agent_tasks,
    as_observation,
    example_observations,
    fit_encoder,
    task_relabeler,
)
from benchmark.agent import (
    concat_observations,
    gather_transitions,
    index_observations,
    num_observations,
)

#: CQL settings the RCE losses do not read: a value other than CQL's default is an error.
UNUSED_CQL_FIELDS = ("lagrange", "lagrange_threshold", "alpha_prime_lr", "entropy_coef",
                     "auto_entropy", "target_entropy", "bc_steps")


@dataclass(frozen=True)
class Config:
    """RCE hyperparameters (google-research rce/rce_agent.py defaults unless noted)."""

    cql: CQLConfig = CQLConfig()
    """The shared actor-critic settings, whose CQL defaults are RCE's values: gamma 0.99,
    classifier and policy lr 3e-4, 2 classifier critics (min for targets and actor), tau 0.005
    (RCE); hidden 3x256 (as our CQL learner; RCE uses 2x256); weight of the conservative gap on
    the logits ``cql_alpha`` 0.1 (CQL alpha of App. B.2, example-based paper; applying it to RCE is
    the data-sharing paper's offline adaptation, Sec. 5), 16 sampled actions per source (App.
    B.2), temperature 1 (CQL repo); log std clamps -20, 2 (rlkit). RCE has a fixed entropy
    coefficient of its own, so the CQL-only fields `UNUSED_CQL_FIELDS` must keep their
    defaults."""
    n_step: int = 10
    """n of the n-step target (RCE: n = 10); 1: the one-step target C' = Ctgt(s', a') (Eq. 3 of
    the example-based paper)."""
    entropy_coef: float = 1e-4
    """Fixed entropy coefficient of the actor loss (RCE: 1e-4 log pi)."""


class RCE(ActorCritic):
    """Offline RCE learner: ``update(batch) -> dict[str, float]``, ``act``, state dicts.

    Args:
        observation_space: The env's observation space, read through ``config.cql.encoder``
            (an int d stands for a flat state Box of d dims, task one-hot included).
        act_dim: Action size; actions live in [-1, 1]^act_dim.
        config: Hyperparameters.
        seed: Seeds parameter init and every sample the learner draws.
        device: torch device of parameters and batches.
    """

    def __init__(self, observation_space: spaces.Space | int, act_dim: int,
                 config: Config = Config(), seed: int = 0, device: str | torch.device = "cpu"):
        default = CQLConfig()
        changed = [f.name for f in fields(CQLConfig) if f.name in UNUSED_CQL_FIELDS
                   and getattr(config.cql, f.name) != getattr(default, f.name)]
        if changed:
            raise ValueError(f"RCE does not use cql.{changed} (its entropy coefficient is "
                             "rce.entropy_coef, fixed); leave them at their defaults")
        if config.n_step < 1:
            raise ValueError(f"n_step must be >= 1, got {config.n_step}")
        super().__init__(observation_space, act_dim, config.cql, seed, device, config=config)

    def sample_noise(self, batch_size: int, num_success: int) -> dict[str, Tensor]:
        """Every random number one update needs, so losses are a pure function of (batch, noise).

        ``target_eps`` (2B + S, |A|): pi at s', s_{t+n} and the success examples; ``obs_eps`` and
        ``next_obs_eps`` (B, N, |A|): the conservative term's pi(s) and pi(s') samples;
        ``uniform`` (B, N, |A|): its uniform actions; ``actor_eps`` (B, |A|): the actor loss's.
        """
        b, n, a, g = batch_size, self.settings.num_samples, self.act_dim, self._generator
        noise = {  # drawn in this order (the stream of every earlier version of this learner)
            "target_eps": torch.randn(2 * b + num_success, a, generator=g),
            "obs_eps": torch.randn(b, n, a, generator=g),
            "next_obs_eps": torch.randn(b, n, a, generator=g),
            "uniform": torch.rand(b, n, a, generator=g) * 2.0 - 1.0,
            "actor_eps": torch.randn(b, a, generator=g),
        }
        return {k: v.to(self.device, non_blocking=True) for k, v in noise.items()}

    def conservative(self, obs: Tensor, actions: Tensor, pi_obs: tuple[Tensor, Tensor],
                     pi_next: tuple[Tensor, Tensor], noise: dict[str, Tensor]
                     ) -> tuple[Tensor, Tensor, dict[str, Tensor]]:
        """The data actions' logits f_e(s, a) (E, B) and the conservative term (E,) with its info.

        RCE's: ``cql_alpha`` times CQL(H)'s gap on the logits, the critics evaluated at the data
        action and the 3N sampled actions in one pass; with ``cql_alpha`` 0 no term (and only the
        data actions). ``pi_obs``/``pi_next`` are the actor's (mean, log std) at s and s'.
        """
        c = self.settings
        if c.cql_alpha == 0.0:
            f_data = self.critic(obs, actions.unsqueeze(1))[..., 0]
            return f_data, f_data.new_zeros(f_data.shape[0]), {}
        b, n, a = obs.shape[0], c.num_samples, self.act_dim
        with torch.no_grad():  # sampled actions: uniform, pi(s), pi(s')
            m0, s0 = (x.detach().unsqueeze(1) for x in pi_obs)
            a_pi, logp_pi = tanh_gaussian_sample(m0, s0, noise["obs_eps"])
            m1, s1 = (x.unsqueeze(1) for x in pi_next)
            a_pn, logp_pn = tanh_gaussian_sample(m1, s1, noise["next_obs_eps"])
            log_q = torch.cat([logp_pi.new_full((b, n), a * LOG_HALF), logp_pi, logp_pn], dim=1)
        sampled = torch.cat([actions.unsqueeze(1), noise["uniform"], a_pi, a_pn], dim=1)
        f = self.critic(obs, sampled)  # (E, B, 1 + 3N) logits
        f_data = f[..., 0]
        t = c.temperature
        gap = (t * torch.logsumexp((f[..., 1:] - log_q) / t, dim=-1) - f_data).mean(-1)  # (E,)
        return f_data, c.cql_alpha * gap, {"critic/cql_gap": gap.mean().detach()}

    def losses(self, obs: Tensor, actions: Tensor, next_obs: Tensor, future_obs: Tensor,
               success: Tensor, noise: dict[str, Tensor]) -> tuple[Tensor, dict[str, Tensor]]:
        """Classifier + conservative + actor loss from the pre-step parameters (features in).

        The encoder learns from the classifier and conservative terms; the actor reads the
        features detached (DrQ-v2; a no-op for ``identity`` features).
        """
        c, rce = self.settings, self.config
        b = obs.shape[0]
        s = success.shape[0]
        gamma = c.discount
        k = b if rce.n_step == 1 else 2 * b  # states whose target classifier the target needs

        pi_obs = self.actor(obs.detach())
        with torch.no_grad():
            states = torch.cat([next_obs, future_obs, success])
            mean, log_std = self.actor(states)
            a_tgt, _ = tanh_gaussian_sample(mean, log_std, noise["target_eps"])
            c_tgt = torch.sigmoid(self.target_critic(states[:k], a_tgt[:k, None]))
            c_tgt = c_tgt.amin(0).squeeze(-1)  # (k,)
            if rce.n_step == 1:  # the one-step target (example-based paper, Eq. 3)
                c_next = c_tgt
            else:
                c_next = (c_tgt[:b] + gamma ** rce.n_step * c_tgt[b:]) / 2.0
            w = c_next / (1.0 - c_next).clamp_min(1e-6)
            y = gamma * w / (gamma * w + 1.0)
            a_success = a_tgt[2 * b:]

        f_data, penalty, penalty_info = self.conservative(
            obs, actions, pi_obs, (mean[:b], log_std[:b]), noise)
        f_success = self.critic(success, a_success.unsqueeze(1)).squeeze(-1)  # (E, S)
        bce_replay = F.binary_cross_entropy_with_logits(
            f_data, y.expand_as(f_data), reduction="none") * (1.0 + gamma * w)
        bce_success = F.binary_cross_entropy_with_logits(
            f_success, torch.ones_like(f_success), reduction="none") * (1.0 - gamma)
        classifier = (bce_replay.sum(-1) + bce_success.sum(-1)) / (b + s)  # (E,)
        critic_loss = (classifier + penalty).sum()

        a_new, logp = tanh_gaussian_sample(*pi_obs, noise["actor_eps"])
        c_new = torch.sigmoid(self.critic(obs.detach(), a_new.unsqueeze(1), detach=True)).amin(0)
        actor_loss = (rce.entropy_coef * logp - c_new.squeeze(-1)).mean()
        info = {
            "critic/loss": critic_loss.detach(),
            "critic/classifier_loss": classifier.mean().detach(),
            "critic/conservative_loss": penalty.mean().detach(), **penalty_info,
            "critic/c_data_mean": torch.sigmoid(f_data).mean().detach(),
            "critic/c_success_mean": torch.sigmoid(f_success).mean().detach(),
            "critic/target_mean": y.mean(), "critic/w_mean": w.mean(),
            "actor/loss": actor_loss.detach(), "actor/entropy": -logp.mean().detach(),
            "actor/c_pi_mean": c_new.mean().detach(),
        }
        return critic_loss + actor_loss, info

    def update(self, batch: dict[str, Tensor]) -> dict[str, float]:
        """One step on classifier critics and actor, then the target update.

        Args:
            batch: ``observations, actions, next_observations, future_observations`` (B, .) and
                ``success_observations`` (S, ...): float32 tensors, or ``{image, state}`` dicts
                of tensors; observations go through the encoder, augmented (an image encoder's
                random shift, each batch its own). With ``n_step`` 1 the target reads s' alone
                and ``future_observations`` is not encoded.
        """
        obs = self.encode(batch["observations"], augment=True)
        success = self.encode(batch["success_observations"], augment=True)
        noise = self.sample_noise(obs.shape[0], success.shape[0])
        with torch.no_grad():  # s' and s_{t+n} feed only the targets: no encoder gradient
            next_obs = self.encode(batch["next_observations"], augment=True)
            future = (next_obs if self.config.n_step == 1
                      else self.encode(batch["future_observations"], augment=True))
        return self.step(obs, torch.as_tensor(batch["actions"], device=self.device), next_obs,
                         future, success, noise)


def future_rows(episode_ids: np.ndarray, n_step: int) -> np.ndarray:
    """For each row t, the row t + n - 1 of the same episode, clipped at the episode's last row.

    ``next_observations[future_rows(...)]`` is then s_{t+n} (or the episode's final state).
    Rows of an episode must be contiguous and in time order (as `benchmark.data.load` returns).
    """
    ep = np.asarray(episode_ids)
    n = len(ep)
    change = np.flatnonzero(np.diff(ep) != 0)
    ends = np.r_[change, n - 1]
    last = np.repeat(ends, np.diff(np.r_[-1, ends]))  # last row of each row's episode
    return np.minimum(np.arange(n) + n_step - 1, last)


LearnerFactory = Callable[[Any, int, Config, int], RCE]
"""``(observation_space, act_dim, config, seed, device=...) -> learner``: `RCE`, or a subclass
with another conservative term (`RCE.conservative`)."""


class MultiTaskRCE:
    """One task-conditioned RCE agent for every task, on task-balanced relabeled batches.

    Replay rows come from `TaskBalancedSampler` (each task's block: own rows, then other tasks'
    rows relabeled to it; RCE reads no reward of them; or, with ``shared_fraction`` None, rows
    uniform over the whole dataset). Success examples of task i are either the next observations
    of task i's own reward-1 rows (the data-sharing paper's adaptation, Sec. 5) or, with
    ``success_examples``, the separate success examples the runner loaded (the example-based
    setting); conditioned on i, ``batch_size // K`` of them per task in each batch. A single-task
    run (``spec.task`` set) is K = 1; without a task indicator nothing is relabeled.

    Args:
        spec: The runner's spec (view ``labeled``: only the reward-1 rows are used; with
            ``success_examples`` any view, and ``spec.success_examples``).
        config: RCE hyperparameters.
        batch_size: Replay rows per update (and success examples per update).
        shared_fraction: Share of each task's replay rows drawn from other tasks; None: pooled.
        success_examples: Read success examples from ``spec.success_examples``.
        learner: Builds the learner (default `RCE`).
    """

    def __init__(self, spec: Any, config: Config, batch_size: int,
                 shared_fraction: float | None, success_examples: bool = False,
                 learner: LearnerFactory = RCE):
        # The learner first: a config its encoder cannot serve fails before any data work.
        self.learner = learner(spec.observation_space, spec.action_space.shape[0], config,
                               spec.seed, device=spec.device)
        fit_encoder(self.learner, spec)
        data = spec.data
        self.tasks = agent_tasks(spec)
        targets = [data.tasks.index(t) for t in self.tasks]
        self.relabel = task_relabeler(spec.suite, len(self.tasks))
        self.data, self.images, self.n_step = data, spec.images, config.n_step
        self.sampler = TaskBalancedSampler(data, targets, batch_size, shared_fraction,
                                           self.relabel, images=self.images)
        self.future = future_rows(data.episode_ids, config.n_step)
        if success_examples:
            self.success = list(example_observations(spec).values())
        else:
            if data.rewards is None or data.rewards.ndim != 1:
                raise ValueError("RCE reads success examples from the 'labeled' view")
            hit = data.rewards >= 1.0
            rows = [np.flatnonzero(hit & (data.task_ids == t)) for t in targets]
            empty = [task for task, r in zip(self.tasks, rows, strict=True) if not len(r)]
            if empty:
                raise ValueError(f"no reward-1 rows (success examples) for tasks {empty}")
            self.success = [gather_transitions(data, r, self.images)["next_observations"]
                            for r in rows]
        # Flat pool of success examples grouped by task, sampled like the sampler's own rows.
        self.success_pool = concat_observations(self.success)
        self.success_sizes = np.array([num_observations(x) for x in self.success])
        self.success_starts = np.r_[0, np.cumsum(self.success_sizes)[:-1]]
        self.per_task = self.sampler.per_task
        self.success_target = np.repeat(targets, self.per_task)
        self.actions = ActionScaler(spec.action_space)

    def sample(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Relabeled replay rows with s_{t+n}, and per-task success examples.

        With ``n_step`` 1, s_{t+n} is s' itself (`future_rows`): the batch's next observations.
        """
        batch = self.sampler.sample(rng)
        batch["actions"] = self.actions.to_unit(batch["actions"])
        if self.n_step == 1:  # future_rows(., 1) is every row itself: s_{t+1} = s'
            future = batch["next_observations"]
        else:
            future = gather_transitions(self.data, self.future[batch["rows"]],
                                        self.images)["next_observations"]
        u = rng.random((len(self.tasks), self.per_task))
        pos = self.success_starts[:, None] + np.floor(u * self.success_sizes[:, None]).astype(int)
        success = index_observations(self.success_pool, pos.reshape(-1))
        if self.relabel is not None:
            future = self.relabel(future, batch["target"])
            success = self.relabel(success, self.success_target)
        batch["future_observations"] = future
        batch["success_observations"] = success
        return batch

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One RCE step."""
        keys = ("observations", "actions", "next_observations", "future_observations",
                "success_observations")
        return self.learner.update({k: as_tensors(batch[k], np.float32) for k in keys})

    def act(self, observation: Any, task: str) -> np.ndarray:
        """The deterministic action for `task` (indicator set to `task` where there is one)."""
        obs = as_observation(observation)
        if self.relabel is not None:
            obs = self.relabel(obs, self.data.tasks.index(task))
        return self.actions.to_env(self.learner.act(obs))

    def state_dict(self) -> dict[str, Any]:
        """The learner's state."""
        return {"learner": self.learner.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`."""
        self.learner.load_state_dict(state["learner"])
