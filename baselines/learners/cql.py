"""Conservative Q-Learning (CQL) for continuous actions: the offline learner of the baselines.

Kumar et al. 2020, "Conservative Q-Learning for Offline Reinforcement Learning": CQL(H) (Eq. 4) with
the importance-sampled logsumexp of App. F (``min_q_version=3`` in aviralkumar2907/CQL), on top of
SAC (Haarnoja et al. 2018) with a tanh-Gaussian actor and two critics. Per critic e:

    TD_e   = E_D[ w (Q_e(s,a) - (r + gamma (1-d) min_e' Qtgt_e'(s', a'~pi(s'))))^2 ]   (no entropy)
    gap_e  = E_D[ w (T logsumexp_j[(Q_e(s,a_j) - log q(a_j)) / T] - Q_e(s,a)) ]
             a_j: N ~ U[-1,1]^|A| (log q = log 0.5^|A|), N ~ pi(s), N ~ pi(s') (log q = log pi)
    L_e    = TD_e + alpha gap_e      or, Lagrange:  TD_e + alpha' (alpha gap_e - threshold)
    actor  = E_D[ w (ent_coef log pi(a~|s) - min_e Q_e(s, a~)) ]

``w`` are optional per-sample weights in [0, 1] (CDS, Yu et al. 2021; CUDS, data sharing without
rewards Sec. 4.2: "applied to both critic and actor training"); without them w = 1. Weighted terms
are averaged over the batch (sum w l / N), so a weight of 0 removes a sample and weights of 1 are
plain CQL. Tasks are told apart by the observation (one-hot in obs): only obs/act dims matter here.
The reward r of TD_e is the batch's reward after ``(r - reward_shift) * reward_scale`` (identity by
default; the CQL repo's AntMaze runs use (r - 0.5) * 4, baselines/configs/antmaze-*.toml). A row
into a failure state (``absorbing``: AntMaze's fallen ant) is terminal with reward r + gamma V_0,
V_0 the value of reward 0 forever (`CQL.update`).

The construction CQL shares with RCE (`baselines.learners.rce`) is `ActorCritic`: the encoder slot
(``encoder``, `baselines.components.encoders`; ``identity`` for state, ``conv`` for images, trained
with the critics as in DrQ), critic ensemble and target,
tanh-Gaussian actor, one fused Adam, the learner's generators, the step, torch.compile, ``act``,
``q_values`` and the state dicts; `CQL` adds the entropy coefficient, alpha' and its losses.

Deviations from the reference code (aviralkumar2907/CQL, d4rl/rlkit/torch/sac/cql.py), none of which
changes the objective:
- The critics are one ensemble with stacked weights evaluated with batched matmuls, and every
  sampled action (data, uniform, pi(s), pi(s')) goes through it in one pass; the first layer applies
  W_s s once per state instead of once per (state, sampled action) pair. Same function, fewer FLOPs.
- Actor, critic, entropy-coefficient and Lagrange losses are built from the parameters before the
  step and summed into one backward (each loss reaches only its own parameters, by detaching);
  rlkit computes them from the same pre-step parameters except that it steps the entropy
  coefficient first (only relevant with ``auto_entropy``, off in the paper).
- log pi of the tanh-squashed sample uses the exact, stable 2 (log 2 - u - softplus(-2u)) where
  rlkit uses log(1 - tanh(u)^2 + 1e-6).
- Network initialisation is PyTorch's nn.Linear default (U(-1/sqrt(fan_in), 1/sqrt(fan_in))) for
  every layer; rlkit uses fan-in init and U(-3e-3, 3e-3) for the last layer.

Speed (perf/bench_cql.py): in float32 an update is GEMM-bound, and on one CPU thread this learner
and plain per-critic, per-source code both run at 70-85% of SGEMM; the fused form pays off with
more threads (bigger matmuls, fewer parallel regions), and bfloat16 activations give ~2x.
"""

from __future__ import annotations

import abc
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from torch import Tensor, nn

from baselines.components.encoders import Encoder, as_tensors, make_encoder, one_observation
from baselines.components.networks import MLP
from benchmark.agent import canonical_config


@dataclass(frozen=True)
class Config:
    """CQL hyperparameters. Defaults: App. B.2 of "Example-based offline RL without rewards".

    The data-sharing paper names CQL as its learner but its text gives no CQL hyperparameters, so
    the same values serve both papers' baselines; per-suite overrides (AntMaze) live in data files.
    """

    encoder: str = "identity"
    """Observation encoder, by name (`baselines.components.encoders`): ``identity`` reads state
    observations; image observations need an image encoder, ``conv`` (DrQ's; the multimodal paper
    profile sets it, baselines/configs/multimodal-paper.toml)."""
    hidden_dims: tuple[int, ...] = (256, 256, 256)
    """Hidden sizes of actor and critics: 3x256 (CQL repo d4rl examples, M=256, three layers)."""
    discount: float = 0.99
    """Discount factor gamma (example-based paper, App. B.2)."""
    critic_lr: float = 3e-4
    """Q-function learning rate (App. B.2)."""
    actor_lr: float = 3e-4
    """Policy learning rate (App. B.2)."""
    num_critics: int = 2
    """Number of Q-functions; the min is used for backup and policy update (App. B.2)."""
    tau: float = 0.005
    """Target network update rate (App. B.2)."""
    cql_alpha: float = 0.1
    """alpha in CQL, the weight of the conservative gap (App. B.2; CQL repo ``min_q_weight``)."""
    num_samples: int = 16
    """Actions per source (uniform, pi(s), pi(s')) in the logsumexp (App. B.2 "number of samples
    used for estimating logsumexp: 16", read per source like ``num_random`` in the CQL repo)."""
    temperature: float = 1.0
    """Logsumexp temperature T (CQL repo ``temp`` default)."""
    lagrange: bool = False
    """Tune alpha' by dual descent on the gap (CQL Eq. 5, ``with_lagrange``); off in App. B.2."""
    lagrange_threshold: float = 5.0
    """Gap threshold tau of the Lagrange variant (CQL repo AntMaze: ``lagrange_thresh=5``)."""
    alpha_prime_lr: float = 3e-4
    """Learning rate of log alpha' (CQL repo: the Q-function learning rate)."""
    entropy_coef: float = 1.0
    """Fixed entropy coefficient when ``auto_entropy`` is off (CQL repo rlkit: ``alpha = 1``)."""
    auto_entropy: bool = False
    """Automatic entropy tuning (App. B.2: False)."""
    target_entropy: float | None = None
    """Target entropy for ``auto_entropy``; None means -|A| (SAC, CQL repo default)."""
    reward_shift: float = 0.0
    """Subtracted from every training reward before `reward_scale` multiplies it: the critic's
    reward is ``(r - reward_shift) * reward_scale`` (CQL repo AntMaze: ``(r - 0.5) * 4``; 0 and 1
    leave rewards as the reward source gives them)."""
    reward_scale: float = 1.0
    """Multiplies the shifted training reward (see `reward_shift`)."""
    bc_steps: int = 0
    """Initial updates whose actor loss is behaviour cloning (CQL repo ``policy_eval_start``; 0 in
    App. B.2, 40k on AntMaze per the CQL repo)."""
    log_std_min: float = -20.0
    """Lower clamp of the actor's log std (rlkit TanhGaussianPolicy LOG_SIG_MIN)."""
    log_std_max: float = 2.0
    """Upper clamp of the actor's log std (rlkit TanhGaussianPolicy LOG_SIG_MAX)."""
    critic_matmul_dtype: str = "float32"
    """Implementation choice, not from a paper: dtype of the critics' hidden x hidden matmuls,
    "float32" (the papers) or "bfloat16": the (E, B K, H) activations and the matmuls producing
    them (W_a a and the hidden layers) run in bfloat16; weights, W_s s, the last layer, Q-values
    and the optimizer stay float32. ~2.5x faster with AVX512-BF16 or AMX, 2.3-2.6x SLOWER on a
    CPU without them (perf/bench_cql.py). Always explicit: a setting that followed the hardware
    ("auto", until 2026-12-25) made one table mix numerics (issue 44), so the numerics are part of
    the config and its hash."""
    compile: bool = False
    """Implementation choice, not from a paper: torch.compile the loss; falls back to eager with a
    warning if compilation fails. On the CPU dev machine it bought 0-5% (1 thread) for 25-50 s of
    compilation, so it is off by default; measure again on GPU."""


LOG_HALF = math.log(0.5)
LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


# ---------------------------------------------------------------------------------------- networks


class CriticEnsemble(nn.Module):
    """``num`` independent MLP critics Q_e(s, a) with stacked weights, one batched matmul per layer.

    ``weights[l]`` is (E, in, out) and ``biases[l]`` (E, 1, out), so critic e is exactly the MLP
    ``Linear(obs+act, h1) -> ReLU -> ... -> Linear(h_L, 1)`` with weight ``weights[l][e].T``.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden_dims: tuple[int, ...], num: int,
                 generator: torch.Generator | None = None,
                 hidden_dtype: torch.dtype = torch.float32):
        super().__init__()
        self.obs_dim, self.act_dim, self.num = obs_dim, act_dim, num
        self.hidden_dtype = hidden_dtype  # dtype of the (E, B K, H) activations; weights stay fp32
        dims = [obs_dim + act_dim, *hidden_dims, 1]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(dims[:-1], dims[1:], strict=True):
            bound = 1.0 / math.sqrt(fan_in)  # nn.Linear's default init
            w = torch.empty(num, fan_in, fan_out).uniform_(-bound, bound, generator=generator)
            b = torch.empty(num, 1, fan_out).uniform_(-bound, bound, generator=generator)
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(b))

    def forward(self, obs: Tensor, actions: Tensor, detach: bool = False) -> Tensor:
        """Q-values of K actions per state: obs (B, ds), actions (B, K, da) -> (E, B, K).

        The first layer applies W_s s + b once per state and adds W_a a per action: the same
        function as Linear(cat(s, a)) without repeating s K times. ``detach`` evaluates the critics
        as constants (for the actor loss: gradients reach the actions, not the critic weights).
        """
        ws = [w.detach() for w in self.weights] if detach else list(self.weights)
        bs = [b.detach() for b in self.biases] if detach else list(self.biases)
        n_states, k, _ = actions.shape
        e = self.num
        w0 = ws[0]
        h_obs = torch.baddbmm(bs[0], obs.expand(e, -1, -1), w0[:, : self.obs_dim])  # (E, B, H)
        dt = self.hidden_dtype  # from here on (E, B K, H) activations, in the hidden dtype
        h_act = torch.matmul(actions.reshape(n_states * k, self.act_dim).to(dt),
                             w0[:, self.obs_dim :].to(dt))
        # In-place ReLUs: fewer fresh (E, B K, H) buffers.
        h = F.relu(h_act.view(e, n_states, k, -1) + h_obs.unsqueeze(2).to(dt), inplace=True)
        h = h.view(e, n_states * k, -1)
        for w, b in zip(ws[1:-1], bs[1:-1], strict=True):  # the FLOPs: (E, B K, H) @ (E, H, H)
            h = F.relu(torch.baddbmm(b.to(dt), h.to(dt), w.to(dt)), inplace=True)
        # The H -> 1 layer as a product and a sum, not a batched matmul: bmm with one output
        # column runs at ~1 GFLOP/s on CPU (forward and weight gradient), this ~3x faster
        # (perf/bench_cql.py); in bfloat16, low-precision products and a float32 sum, so
        # Q-values keep float32 resolution.
        q = (h * ws[-1].transpose(1, 2).to(dt)).sum(-1, dtype=torch.float32)
        return (q + bs[-1][..., 0]).view(e, n_states, k)


class TanhGaussianActor(MLP):
    """SAC actor: MLP -> (mean, log std) of a Gaussian, squashed by tanh into [-1, 1]^|A|."""

    def __init__(self, obs_dim: int, act_dim: int, hidden_dims: tuple[int, ...],
                 log_std_min: float, log_std_max: float, generator: torch.Generator | None = None):
        super().__init__([obs_dim, *hidden_dims, 2 * act_dim], generator)
        self.log_std_min, self.log_std_max = log_std_min, log_std_max

    def forward(self, obs: Tensor) -> tuple[Tensor, Tensor]:
        """Mean and clamped log std of the pre-tanh Gaussian, each (B, |A|)."""
        mean, log_std = super().forward(obs).chunk(2, dim=-1)
        return mean, log_std.clamp(self.log_std_min, self.log_std_max)


def tanh_gaussian_sample(mean: Tensor, log_std: Tensor, eps: Tensor) -> tuple[Tensor, Tensor]:
    """Reparameterised a = tanh(mean + std eps) and log pi(a) (summed over action dims).

    ``mean``/``log_std`` broadcast against ``eps`` (..., |A|); log |d tanh(u)/du| is
    2 (log 2 - u - softplus(-2u)), exact and stable for large |u|.
    """
    u = mean + log_std.exp() * eps
    log_prob = -0.5 * eps.square() - log_std - LOG_SQRT_2PI
    log_prob = log_prob - 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    return torch.tanh(u), log_prob.sum(-1)


def tanh_gaussian_log_prob(mean: Tensor, log_std: Tensor, actions: Tensor) -> Tensor:
    """Log pi(a) of given actions in (-1, 1) (behaviour cloning warm-up), clipped off +-1."""
    u = torch.atanh(actions.clamp(-1.0 + 1e-6, 1.0 - 1e-6))
    eps = (u - mean) * torch.exp(-log_std)
    log_prob = -0.5 * eps.square() - log_std - LOG_SQRT_2PI
    log_prob = log_prob - 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    return log_prob.sum(-1)


# ---------------------------------------------------------------------------------------- core


CRITIC_DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16}


def resolve_matmul_dtype(name: str) -> torch.dtype:
    """The torch dtype of a ``critic_matmul_dtype`` setting."""
    try:
        return CRITIC_DTYPES[name]
    except KeyError:
        raise ValueError(f"critic_matmul_dtype {name!r}: expected one of "
                         f"{list(CRITIC_DTYPES)}") from None


def state_space(obs_dim: int) -> spaces.Box:
    """A flat state Box of `obs_dim` dims (what an int observation size stands for)."""
    return spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)


class ActorCritic(abc.ABC):
    """The conservative actor-critic core CQL and RCE share: networks, optimizer, targets, RNG.

    Builds the encoder (``settings.encoder`` for `observation_space`), the critic ensemble and its
    target, the tanh-Gaussian actor, one fused Adam over critic (+ encoder), actor and any
    ``extra_groups``, and the learner's own generators; provides the step (one backward of the
    summed loss, Adam, Polyak target update), optional torch.compile of ``losses``, ``act``,
    ``q_values`` and the state dicts. A learner subclasses it with its ``losses`` and ``update``.

    Image observations (an image encoder, e.g. ``conv``) follow DrQ / DrQ-v2 (Kostrikov et al.
    2020; Yarats et al. 2021): one encoder shared by actor and critics, in the critic's optimizer
    group (critic learning rate), trained by the critic loss alone; the actor reads its features
    detached; s' is encoded by the online encoder without gradient for the targets (no target
    encoder, as DrQ-v2); training batches are randomly shifted (`encode` with ``augment``) from
    the learner's generator ``seed + 1``, ``act`` and ``q_values`` never are.

    Args:
        observation_space: The env's observation space (an int d stands for a flat state Box).
        act_dim: Action size; actions live in [-1, 1]^act_dim.
        settings: The shared settings, kept as ``self.settings`` (CQL's `Config`; a learner
            whose config nests it passes ``config.cql``).
        seed: Seeds parameter init (generator ``seed``) and every sample the learner draws
            (``seed + 1`` for updates, ``seed + 2`` for sampled actions in ``act``).
        device: torch device of parameters and batches.
        extra_groups: Further optimizer parameter groups (e.g. CQL's log alpha), after the
            critic's and the actor's.
        config: The learner's own config, kept as ``self.config``, saved in the state dict and
            checked on load (default: `settings`).
        encoder: An encoder the method built itself (ACL's pretrained, frozen embedding,
            `baselines.components.representation`) instead of ``settings.encoder`` from the
            registry; its parameters train with the critic where they require gradients.
    """

    def __init__(self, observation_space: spaces.Space | int, act_dim: int, settings: Config,
                 seed: int = 0, device: str | torch.device = "cpu",
                 extra_groups: Sequence[dict[str, Any]] = (), config: Any = None,
                 encoder: Encoder | None = None):
        if isinstance(observation_space, int):
            observation_space = state_space(observation_space)
        self.settings = c = settings
        self.config = settings if config is None else config
        self.observation_space, self.act_dim = observation_space, act_dim
        self.device = torch.device(device)
        g = torch.Generator().manual_seed(seed)
        # The encoder draws its init first (``identity`` has no parameters: nothing is drawn).
        if encoder is None:
            encoder = make_encoder(c.encoder, observation_space, g)
        self.encoder = encoder.to(self.device)
        self.obs_dim = obs_dim = self.encoder.out_dim
        dtype = resolve_matmul_dtype(c.critic_matmul_dtype)
        self.critic = CriticEnsemble(obs_dim, act_dim, c.hidden_dims, c.num_critics, g,
                                     dtype).to(self.device)
        self.target_critic = CriticEnsemble(obs_dim, act_dim, c.hidden_dims, c.num_critics,
                                            None, dtype).to(self.device)
        self.target_critic.load_state_dict(self.critic.state_dict())
        self.target_critic.requires_grad_(False)
        self.actor = TanhGaussianActor(obs_dim, act_dim, c.hidden_dims, c.log_std_min,
                                       c.log_std_max, g).to(self.device)
        groups: list[dict[str, Any]] = [
            {"params": [*self.critic.parameters(), *self.encoder.parameters()],
             "lr": c.critic_lr},
            {"params": list(self.actor.parameters()), "lr": c.actor_lr},
            *extra_groups,
        ]
        # One Adam over every group equals separate Adams (its update is per element).
        self.optimizer = torch.optim.Adam(groups, **_fastest_adam_kwargs(self.device))
        self._online = list(self.critic.parameters())
        self._target = list(self.target_critic.parameters())
        # Samples on CPU from our own generator, then moved: the same stream on every device.
        self._generator = torch.Generator().manual_seed(seed + 1)
        self._act_generator = torch.Generator().manual_seed(seed + 2)
        self.steps = 0
        self._compiled = None
        if c.compile:
            try:
                self._compiled = torch.compile(self.losses, dynamic=False)
            except Exception as err:  # pragma: no cover - depends on the installation
                warnings.warn(f"torch.compile unavailable ({err!r}); using eager", stacklevel=2)

    @abc.abstractmethod
    def losses(self, *args: Any) -> tuple[Tensor, dict[str, Tensor]]:
        """The learner's summed loss and its info, from the pre-step parameters."""

    def encode(self, obs: Any, augment: bool = False) -> Tensor:
        """Features (B, obs_dim) of an observation batch (B, *shape) or ``{image, state}`` dict.

        ``augment``: a training batch, augmented by an image encoder (DrQ's random shift) from
        the learner's own generator; ``identity`` draws nothing, so state runs are unaffected.
        """
        return self.encoder(as_tensors(obs, device=self.device),
                            self._generator if augment else None)

    def _losses(self, *args: Any) -> tuple[Tensor, dict[str, Tensor]]:
        if self._compiled is not None:
            try:
                return self._compiled(*args)
            except Exception as err:  # compile errors surface at the first call
                warnings.warn(f"torch.compile failed ({type(err).__name__}: {err}); using eager",
                              stacklevel=3)
                self._compiled = None
        return self.losses(*args)

    def step(self, *args: Any) -> dict[str, float]:
        """Losses of ``args``, one backward and Adam step, the target update; info as floats."""
        loss, info = self._losses(*args)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        with torch.no_grad():
            torch._foreach_lerp_(self._target, self._online, self.settings.tau)
        self.steps += 1
        # One device->host transfer for all statistics.
        values = torch.stack([v.float() for v in info.values()]).tolist()
        return dict(zip(info, values, strict=True))

    # -------------------------------------------------------------------------------- inference

    @torch.no_grad()
    def act(self, obs: Any, deterministic: bool = True) -> np.ndarray:
        """Action(s) in [-1, 1] for one observation or a batch: tanh(mean), or a sample.

        Never augmented: the encoder sees the observation as the env gave it.
        """
        x, single = one_observation(obs, self.observation_space)
        mean, log_std = self.actor(self.encoder(as_tensors(x, device=self.device)))
        if deterministic:
            action = torch.tanh(mean)
        else:
            eps = torch.randn(mean.shape, generator=self._act_generator).to(self.device)
            action = tanh_gaussian_sample(mean, log_std, eps)[0]
        action = action.cpu().numpy()
        return action[0] if single else action

    @torch.no_grad()
    def q_values(self, obs: Any, actions: Tensor, chunk: int = 65536) -> Tensor:
        """Min_e Q_e(s, a) for obs (n, ...), actions (n, da) -> (n,), chunked, without gradients.

        ``obs``: states (n, ...) or an image observation batch (dict); not augmented.
        """
        actions = torch.as_tensor(actions, dtype=torch.float32, device=self.device)
        if isinstance(obs, Mapping):
            obs = as_tensors(obs, device=self.device)
            parts = [{k: v[i:i + chunk] for k, v in obs.items()}
                     for i in range(0, len(actions), chunk)]
        else:
            obs = torch.as_tensor(obs, dtype=torch.float32, device=self.device)
            parts = obs.split(chunk)
        out = [self.critic(self.encoder(o), a.unsqueeze(1)).amin(0).squeeze(-1)
               for o, a in zip(parts, actions.split(chunk), strict=True)]
        return torch.cat(out) if out else actions.new_zeros(0)

    # -------------------------------------------------------------------------------- state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume training bit for bit (networks, optimizer, RNG, step)."""
        return {
            "config": asdict(self.config),
            "encoder": self.encoder.state_dict(),
            "critic": self.critic.state_dict(),
            "target_critic": self.target_critic.state_dict(),
            "actor": self.actor.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "generator": self._generator.get_state(),
            "act_generator": self._act_generator.get_state(),
            "steps": self.steps,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what ``state_dict`` returned (the config must match)."""
        saved, mine = _as_tuples(state["config"]), asdict(self.config)
        # A field added since the state was saved matches at its implied value (the value every
        # learner had before it existed), so an interrupted run resumes across such a change.
        if canonical_config(saved) != canonical_config(mine):
            raise ValueError(f"config mismatch: saved {saved}, learner {mine}")
        self.encoder.load_state_dict(state["encoder"])
        self.critic.load_state_dict(state["critic"])
        self.target_critic.load_state_dict(state["target_critic"])
        self.actor.load_state_dict(state["actor"])
        self.optimizer.load_state_dict(state["optimizer"])
        self._generator.set_state(state["generator"])
        self._act_generator.set_state(state["act_generator"])
        self.steps = int(state["steps"])


def _as_tuples(value: Any) -> Any:
    """A saved config dict with lists back as tuples (nested configs included)."""
    if isinstance(value, dict):
        return {k: _as_tuples(v) for k, v in value.items()}
    return tuple(value) if isinstance(value, list) else value


# ---------------------------------------------------------------------------------------- learner


class CQL(ActorCritic):
    """CQL learner: ``update(batch) -> dict[str, float]``, ``act``, ``q_values``, state dicts.

    Args:
        observation_space: The env's observation space, read through ``config.encoder`` (an
            int d stands for a flat state Box of d dims, task one-hot included).
        act_dim: action size; actions live in [-1, 1]^act_dim.
        config: hyperparameters (defaults: the paper's).
        seed: seeds parameter init and every sample the learner draws (its own torch.Generator).
        device: torch device of parameters and batches.
        encoder: A method's own encoder instead of ``config.encoder`` (`ActorCritic`).
    """

    def __init__(self, observation_space: spaces.Space | int, act_dim: int,
                 config: Config = Config(), seed: int = 0, device: str | torch.device = "cpu",
                 encoder: Encoder | None = None):
        c = config
        device = torch.device(device)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(c.entropy_coef), device=device))
        self.log_alpha_prime = nn.Parameter(torch.zeros((), device=device))  # alpha' = 1
        self.target_entropy = -float(act_dim) if c.target_entropy is None else c.target_entropy
        extra: list[dict[str, Any]] = []
        if c.auto_entropy:  # rlkit steps log alpha with the policy learning rate
            extra.append({"params": [self.log_alpha], "lr": c.actor_lr})
        if c.lagrange:
            extra.append({"params": [self.log_alpha_prime], "lr": c.alpha_prime_lr})
        super().__init__(observation_space, act_dim, c, seed, device, extra, encoder=encoder)

    # -------------------------------------------------------------------------------- sampling

    def sample_noise(self, batch_size: int) -> dict[str, Tensor]:
        """Every random number one update needs, so losses are a pure function of (batch, noise).

        ``uniform`` (B, N, |A|): the uniform actions; ``obs_eps`` (B, N+1, |A|): standard normal
        noise for pi(s), column 0 for the actor loss and 1..N for the logsumexp; ``next_obs_eps``
        likewise for pi(s'), column 0 for the TD backup and 1..N for the logsumexp.
        """
        n, a, g = self.config.num_samples, self.act_dim, self._generator
        noise = {
            "uniform": torch.rand(batch_size, n, a, generator=g) * 2.0 - 1.0,
            "obs_eps": torch.randn(batch_size, n + 1, a, generator=g),
            "next_obs_eps": torch.randn(batch_size, n + 1, a, generator=g),
        }
        return {k: v.to(self.device, non_blocking=True) for k, v in noise.items()}

    # -------------------------------------------------------------------------------- losses

    def critic_loss(self, obs: Tensor, actions: Tensor, rewards: Tensor, next_obs: Tensor,
                    terminated: Tensor, weights: Tensor, pi_obs: tuple[Tensor, Tensor],
                    pi_next: tuple[Tensor, Tensor], noise: dict[str, Tensor]
                    ) -> tuple[Tensor, dict[str, Tensor]]:
        """TD + conservative loss, summed over critics (each critic's gradient is its own loss's).

        ``pi_obs``/``pi_next`` are the actor's (mean, log std) at s and s', treated as constants.
        """
        c = self.config
        n = c.num_samples
        with torch.no_grad():
            mean, log_std = (x.detach().unsqueeze(1) for x in pi_obs)
            mean_next, log_std_next = (x.detach().unsqueeze(1) for x in pi_next)
            a_obs, logp_obs = tanh_gaussian_sample(mean, log_std, noise["obs_eps"][:, 1:])
            a_next, logp_next = tanh_gaussian_sample(mean_next, log_std_next, noise["next_obs_eps"])
            q_next = self.target_critic(next_obs, a_next[:, :1]).amin(0).squeeze(-1)  # (B,)
            td_target = rewards + c.discount * (1.0 - terminated) * q_next
            # log q(a_j) of each sampled action: uniform density 0.5^|A|, policy samples log pi.
            log_q = torch.cat([logp_obs.new_full((obs.shape[0], n), self.act_dim * LOG_HALF),
                               logp_obs, logp_next[:, 1:]], dim=1)  # (B, 3N)

        # Data action + 3N sampled actions per state, all critics, one pass.
        sampled = torch.cat([actions.unsqueeze(1), noise["uniform"], a_obs, a_next[:, 1:]], dim=1)
        q = self.critic(obs, sampled)  # (E, B, 1 + 3N)
        q_data = q[..., 0]
        td = (weights * (q_data - td_target).square()).mean(-1)  # (E,)
        t = c.temperature
        logsumexp = t * torch.logsumexp((q[..., 1:] - log_q) / t, dim=-1)  # (E, B)
        gap = (weights * (logsumexp - q_data)).mean(-1)  # (E,)
        conservative = c.cql_alpha * gap
        info = {}
        if c.lagrange:
            alpha_prime = self.log_alpha_prime.exp().clamp(0.0, 1e6)
            conservative = alpha_prime.detach() * (conservative - c.lagrange_threshold)
            # Dual ascent on alpha': minimise -alpha' (alpha gap - threshold), mean over critics.
            slack = c.cql_alpha * gap.detach() - c.lagrange_threshold
            alpha_prime_loss = -(alpha_prime * slack).mean()
            info["critic/alpha_prime"] = alpha_prime.detach()
            info["critic/alpha_prime_loss"] = alpha_prime_loss.detach()
        else:
            alpha_prime_loss = q.new_zeros(())
        loss = (td + conservative).sum() + alpha_prime_loss
        info.update({
            "critic/loss": loss.detach(),
            "critic/td_loss": td.detach().mean(),
            "critic/cql_gap": gap.detach().mean(),
            "critic/cql_loss": conservative.detach().mean(),
            "critic/q_mean": q_data.detach().mean(),
            "critic/q_random_mean": q[..., 1 : 1 + n].detach().mean(),
            "critic/q_pi_mean": q[..., 1 + n :].detach().mean(),
            "critic/target_mean": td_target.mean(),
        })
        return loss, info

    def actor_loss(self, obs: Tensor, actions: Tensor, weights: Tensor,
                   pi_obs: tuple[Tensor, Tensor], noise: dict[str, Tensor], bc: Tensor
                   ) -> tuple[Tensor, dict[str, Tensor]]:
        """SAC policy loss against min_e Q_e (critics as constants); BC loss while ``bc`` is 1.

        ``obs`` are features the actor reads detached (the encoder learns from the critic).
        """
        mean, log_std = pi_obs
        a_new, logp = tanh_gaussian_sample(mean, log_std, noise["obs_eps"][:, 0])
        q_new = self.critic(obs.detach(), a_new.unsqueeze(1), detach=True).amin(0).squeeze(-1)
        ent_coef = self.log_alpha.detach().exp()
        sac = weights * (ent_coef * logp - q_new)
        bc_term = weights * (ent_coef * logp - tanh_gaussian_log_prob(mean, log_std, actions))
        loss = torch.lerp(sac, bc_term, bc).mean()
        info = {"actor/loss": loss.detach(), "actor/entropy": -logp.detach().mean(),
                "actor/log_std_mean": log_std.detach().mean(),
                "actor/q_pi_mean": q_new.detach().mean()}
        if self.config.auto_entropy:
            excess = weights * (logp.detach() + self.target_entropy)
            alpha_loss = -(self.log_alpha * excess).mean()
            loss = loss + alpha_loss
            info["alpha/loss"] = alpha_loss.detach()
        info["alpha/entropy_coef"] = ent_coef
        return loss, info

    def losses(self, obs: Tensor, actions: Tensor, rewards: Tensor, next_obs: Tensor,
               terminated: Tensor, weights: Tensor, noise: dict[str, Tensor], bc: Tensor
               ) -> tuple[Tensor, dict[str, Tensor]]:
        """Actor + critic (+ alpha, alpha') loss of one update, from the pre-step parameters.

        ``obs``/``next_obs`` are encoder features. The encoder learns from the critic loss only:
        the actor reads them detached (DrQ-v2, Yarats et al. 2021: "we stop the actor gradient
        from propagating to the encoder"); for ``identity`` features detaching changes nothing.
        """
        pi_obs = self.actor(obs.detach())
        with torch.no_grad():  # s' only feeds sampled actions, which are constants for every loss
            pi_next = self.actor(next_obs)
        critic_loss, critic_info = self.critic_loss(obs, actions, rewards, next_obs, terminated,
                                                    weights, pi_obs, pi_next, noise)
        actor_loss, actor_info = self.actor_loss(obs, actions, weights, pi_obs, noise, bc)
        return critic_loss + actor_loss, critic_info | actor_info

    # -------------------------------------------------------------------------------- update

    def update(self, batch: dict[str, Tensor], weights: Tensor | None = None) -> dict[str, float]:
        """One gradient step on actor and critics, then the target update.

        Args:
            batch: ``observations`` (B, ...), ``actions`` (B, da), ``rewards`` (B,),
                ``next_observations`` (B, ...), ``terminated`` (B,) float, optional ``weights``
                (B,) and ``absorbing`` (B,) float: 1 where s' is a failure state
                (`benchmark.envs.Domain.failure`), an absorbing state of reward 0 (Kostrikov et
                al. 2019, "Discriminator-Actor-Critic", absorbing states): the row's target is
                r + gamma V_0 with V_0 = (0 - reward_shift) reward_scale / (1 - gamma), the value
                of reward 0 forever, instead of a bootstrap from a state the data never leaves
                from. Observations (states, or ``{image, state}`` dicts of tensors) go through
                the encoder, augmented (an image encoder's random shift; s and s' each their
                own, as DrQ).
            weights: per-sample weights in [0, 1] (or pass them as ``batch["weights"]``).

        Returns:
            Namespaced floats (``critic/...``, ``actor/...``, ``alpha/...``).
        """
        if weights is None:
            weights = batch.get("weights")
        elif "weights" in batch:
            raise ValueError("weights given twice: as an argument and as batch['weights']")
        obs = self.encode(batch["observations"], augment=True)
        b, dev = obs.shape[0], self.device  # batches may come from the CPU: moved (else no-ops)
        weights = (obs.new_ones(b) if weights is None
                   else weights.reshape(b).to(dev, obs.dtype, non_blocking=True))
        noise = self.sample_noise(b)
        bc = obs.new_tensor(float(self.steps < self.config.bc_steps))
        with torch.no_grad():  # s' feeds only targets and sampled actions: no encoder gradient
            next_obs = self.encode(batch["next_observations"], augment=True)
        rewards = batch["rewards"].reshape(b).to(dev, obs.dtype, non_blocking=True)
        c = self.config
        if c.reward_shift != 0.0 or c.reward_scale != 1.0:
            rewards = (rewards - c.reward_shift) * c.reward_scale
        terminated = batch["terminated"].reshape(b).to(dev, obs.dtype, non_blocking=True)
        if "absorbing" in batch:  # r + gamma V_0 as a terminal reward (a terminated row stays so)
            absorbing = batch["absorbing"].reshape(b).to(dev, obs.dtype) * (1.0 - terminated)
            stay = (0.0 - c.reward_shift) * c.reward_scale / (1.0 - c.discount)
            rewards = rewards + absorbing * (c.discount * stay)
            terminated = terminated + absorbing
        return self.step(obs, batch["actions"].to(dev, non_blocking=True), rewards, next_obs,
                         terminated, weights, noise, bc)

    # -------------------------------------------------------------------------------- state

    def state_dict(self) -> dict[str, Any]:
        """The core's state and the entropy coefficient and alpha'."""
        return super().state_dict() | {
            "log_alpha": self.log_alpha.detach().clone(),
            "log_alpha_prime": self.log_alpha_prime.detach().clone(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what ``state_dict`` returned (the config must match)."""
        super().load_state_dict(state)
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
            self.log_alpha_prime.copy_(state["log_alpha_prime"])


def _fastest_adam_kwargs(device: torch.device) -> dict[str, bool]:
    """Fused Adam where this torch build has it for the device (CPU: torch >= 2.4), else foreach."""
    try:
        torch.optim.Adam([nn.Parameter(torch.zeros(1, device=device))], fused=True)
        return {"fused": True}
    except (RuntimeError, TypeError):  # pragma: no cover - old torch or exotic device
        return {"foreach": True}
