"""A state representation pretrained on the whole dataset without rewards: ACL's.

ACL, attentive contrastive learning: Yang and Nachum 2021, "Representation Matters: Offline
Pretraining for Sequential Decision Making", ICML (the data-sharing paper's ACL [73], Table 4).

Pretraining (`pretrain_acl`) reads windows of ``window`` consecutive steps of an episode, each
step one token: a one-hot of its position, the state and the action (no reward: the data-sharing
paper uses "the version of ACL without inputting reward labels"). BERT-style corruption, drawn
per token and separately for its state and its action part: dropped (replaced by a learned
"missing" vector) with probability 0.3, switched (replaced by the same step of the next window
in the batch) with 0.15, kept with 0.15; those 60% of state parts are predicted. A linear layer
to ``model_dim`` with ReLU, one self-attention block (``heads`` heads of ``key_dim``, dropout,
residual, LayerNorm), a ReLU feed-forward layer and a linear output give each token a
prediction; the loss is InfoNCE between the predictions at the corrupted state positions and the
state embedder's embeddings of the true states there (dot-product energies, every other such
position in the batch a negative). The embedder is an MLP, state -> ``embedder_hidden`` ->
``embedding_dim``, with swish; it learns through the targets. Afterwards the transformer is
dropped: downstream learners read the frozen embedder alone (`PretrainedEmbedding`).

Sizes and settings are those of the authors' public code (google-research/rl_repr, its ACL
learner and ``run_acl_brac.sh``): windows of 8, embedding 256, embedder 256-256, model 256, 4
heads of 128, one block, dropout 0.1, attention of each step to itself and the later steps
(its default ``direction``), Adam 1e-4, batch 256, 200k steps, no action-prediction loss (its
``predict_actions`` flag is off by default), embedding frozen downstream.

Decisions: windows end at a uniformly drawn row and repeat the episode's first state before it
(its actions zero), as that code pads; the corruption probabilities are marginals drawn from one
uniform per part (keep, switch and drop exclusive); nn.Linear's default init, not Keras's
VarianceScaling; a domain's task indicator is not embedded but passed beside the embedding (one
task-conditioned agent needs it; the indicator says which task collected a window, not what the
state is).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from torch import Tensor, nn

from baselines.components.encoders import Encoder, as_tensors, has_images, make_encoder
from baselines.components.networks import ActionScaler, mlp


@dataclass(frozen=True)
class ACLConfig:
    """ACL pretraining; defaults from the authors' code (rl_repr ACL learner, run_acl_brac.sh)."""

    steps: int = 200_000
    """Pretraining steps (``--embed_pretraining_steps 200_000``); not counted as training steps."""
    batch_size: int = 256
    """Windows per step (``--batch_size``)."""
    window: int = 8
    """Steps per window (``--embed_training_window 8``)."""
    embedding_dim: int = 256
    """Size of the state embedding the downstream learner reads (``--state_embed_dim 256``)."""
    embedder_hidden: tuple[int, ...] = (256, 256)
    """Hidden sizes of the state embedder (ACL learner ``hidden_dims``), swish."""
    model_dim: int = 256
    """Width of the token projection and the feed-forward layer (``preprocess_dim``)."""
    heads: int = 4
    """Attention heads (``num_heads``)."""
    key_dim: int = 128
    """Size of each head's queries, keys and values (Keras ``key_dim``)."""
    dropout: float = 0.1
    """Dropout after attention (the transformer block's rate)."""
    lr: float = 1e-4
    """Adam learning rate (``state_embed_lr`` falls back to 1e-4)."""
    drop_prob: float = 0.3
    """Probability that a token's state (action) part is replaced by the learned missing vector."""
    switch_prob: float = 0.15
    """Probability that it is replaced by the same step of the next window in the batch."""
    keep_prob: float = 0.15
    """Probability that it stays as it is but is predicted all the same."""

    def __post_init__(self) -> None:
        if self.steps < 0 or self.batch_size < 2 or self.window < 1:
            raise ValueError(f"ACL: steps >= 0, batch_size >= 2 and window >= 1 expected, got "
                             f"{self.steps}, {self.batch_size}, {self.window}")
        probs = (self.drop_prob, self.switch_prob, self.keep_prob)
        if min(probs) < 0 or not 0 < sum(probs) <= 1:
            raise ValueError(f"ACL: corruption probabilities {probs} must be >= 0 and sum to "
                             "(0, 1]")


class Windows:
    """Windows of consecutive steps of the data's episodes, ending at uniformly drawn rows.

    Args:
        episode_ids: (N,) the episode of each row; every episode's rows are contiguous and in
            time order (as `benchmark.data` loads them).
        window: Steps per window.

    Raises:
        ValueError: An episode's rows are not contiguous.
    """

    def __init__(self, episode_ids: np.ndarray, window: int):
        ids = np.asarray(episode_ids)
        starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
        if len(starts) != len(np.unique(ids)):
            raise ValueError("ACL windows need each episode's rows contiguous; the data's "
                             "episode_ids interleave")
        self.first = np.repeat(starts, np.diff(np.r_[starts, len(ids)]))  # (N,) episode start
        self.offsets = np.arange(1 - window, 1)  # the window's steps relative to its last row
        self.n = len(ids)

    def rows(self, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (B, W) rows of windows ending at `ends`, and which of them lie in the episode.

        Steps before the episode's start repeat its first row (their action is zeroed by the
        caller, as the authors' code pads).
        """
        idx = ends[:, None] + self.offsets
        inside = idx >= self.first[ends][:, None]
        return np.where(inside, idx, self.first[ends][:, None]), inside


class ACLModel(nn.Module):
    """ACL's state embedder and the masked-token transformer that trains it.

    Args:
        state_dim: Size of the states it reads (task indicator removed).
        act_dim: Action size.
        config: Sizes and corruption settings.
        generator: Draws the initial weights and the missing vectors (zero, as the authors').
    """

    def __init__(self, state_dim: int, act_dim: int, config: ACLConfig,
                 generator: torch.Generator | None = None):
        super().__init__()
        c = self.config = config
        self.embedder = mlp([state_dim, *c.embedder_hidden, c.embedding_dim], generator,
                            activation="swish")
        self.missing_state = nn.Parameter(torch.zeros(state_dim))
        self.missing_action = nn.Parameter(torch.zeros(act_dim))
        inner = c.heads * c.key_dim
        self.token = mlp([c.window + state_dim + act_dim, c.model_dim], generator)
        self.qkv = mlp([c.model_dim, 3 * inner], generator)
        self.out = mlp([inner, c.model_dim], generator)
        self.norm = nn.LayerNorm(c.model_dim, eps=1e-6)
        self.head = mlp([c.model_dim, c.model_dim, c.embedding_dim], generator)
        # Step i attends to steps j >= i (the authors' default "backward" direction).
        w = c.window
        self.register_buffer("attend", torch.ones(w, w, dtype=torch.bool).triu(), persistent=False)
        self.register_buffer("position", torch.eye(w), persistent=False)

    def corrupt(self, x: Tensor, missing: Tensor, generator: torch.Generator
                ) -> tuple[Tensor, Tensor]:
        """(B, W, D) parts with BERT-style corruption, and the (B, W) mask of predicted ones."""
        c = self.config
        u = torch.rand(x.shape[:2], generator=generator).to(x.device)  # a CPU generator
        drop = u < c.drop_prob
        switch = (u >= c.drop_prob) & (u < c.drop_prob + c.switch_prob)
        predicted = u < c.drop_prob + c.switch_prob + c.keep_prob
        x = torch.where(switch[..., None], x.roll(-1, dims=0), x)
        return torch.where(drop[..., None], missing.expand_as(x), x), predicted

    def predict(self, states: Tensor, actions: Tensor,
                generator: torch.Generator | None = None) -> Tensor:
        """(B, W, E) predictions of each step's state embedding from the (corrupted) windows.

        With a `generator` and ``self.training``, dropout after attention draws from it.
        """
        c = self.config
        b, w = states.shape[:2]
        pos = self.position.expand(b, w, w)
        h = F.relu(self.token(torch.cat([pos, states, actions], -1)))  # (B, W, model_dim)
        q, k, v = self.qkv(h).view(b, w, 3, c.heads, c.key_dim).permute(2, 0, 3, 1, 4)
        att = F.scaled_dot_product_attention(q, k, v, attn_mask=self.attend)  # (B, H, W, key)
        att = self.out(att.transpose(1, 2).reshape(b, w, -1))
        if self.training and c.dropout > 0 and generator is not None:
            keep = torch.rand(att.shape, generator=generator).to(att.device) >= c.dropout
            att = att * keep / (1 - c.dropout)
        return self.head(self.norm(h + att))

    def loss(self, states: Tensor, actions: Tensor, generator: torch.Generator
             ) -> tuple[Tensor, dict[str, Tensor]]:
        """InfoNCE of the corrupted windows (B, W, ·); ``(loss, info)`` with ``acl/`` keys."""
        s_in, predicted = self.corrupt(states, self.missing_state, generator)
        a_in, _ = self.corrupt(actions, self.missing_action, generator)
        if not predicted.any():  # a tiny batch drew no predicted state: predict them all
            predicted = torch.ones_like(predicted)
        prediction = self.predict(s_in, a_in, generator)[predicted]  # (M, E)
        target = self.embedder(states[predicted])  # (M, E), the embedder learns through these
        energy = prediction @ target.T  # (M, M): the diagonal pairs are the positives
        loss = (torch.logsumexp(energy, 1) - energy.diagonal()).mean()
        accuracy = (energy.argmax(1) == torch.arange(len(energy), device=energy.device))
        return loss, {"acl/loss": loss.detach(), "acl/accuracy": accuracy.float().mean()}


def split_columns(dim: int, indicator: slice | None) -> tuple[Tensor, Tensor]:
    """The state columns and the task-indicator columns of `dim` features (int64 tensors)."""
    keep = np.zeros(dim, bool)
    if indicator is not None:
        keep[indicator] = True
    columns = np.arange(dim)
    return torch.from_numpy(columns[~keep]), torch.from_numpy(columns[keep])


class PretrainedEmbedding(Encoder):
    """Frozen features ``[embedder(state), task indicator]`` of a pretrained ACL embedder.

    Args:
        base: The configured encoder the states pass through first (``identity``, or
            ``standardize`` fitted to the data), kept with its statistics.
        embedder: The pretrained state embedder (an `baselines.components.networks.MLP`).
        indicator: The observation's task-indicator slice (passed beside the embedding), or
            None when observations carry none.
    """

    def __init__(self, base: Encoder, embedder: nn.Module, indicator: slice | None):
        super().__init__()
        self.base, self.embedder = base, embedder
        state, task = split_columns(base.out_dim, indicator)
        self.register_buffer("state_columns", state, persistent=False)
        self.register_buffer("indicator_columns", task, persistent=False)
        self.out_dim = embedder.layers[-1].out_features + len(task)
        self.requires_grad_(False)

    def forward(self, obs: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """``[embedding (B, E), indicator (B, K)]`` of state observations (no augmentation)."""
        x = self.base(obs)
        return torch.cat([self.embedder(x.index_select(1, self.state_columns)),
                          x.index_select(1, self.indicator_columns)], 1)


def untrained_embedding(observation_space: spaces.Space, config: ACLConfig, base_encoder: str,
                        indicator: slice | None) -> PretrainedEmbedding:
    """An embedding of `pretrain_acl`'s shape with untrained weights, to load trained ones into.

    Raises:
        ValueError: Image observations (ACL here reads states).
    """
    if has_images(observation_space):
        raise ValueError("ACL reads state observations; run a state profile")
    base = make_encoder(base_encoder, observation_space)
    state_dim = len(split_columns(base.out_dim, indicator)[0])
    embedder = mlp([state_dim, *config.embedder_hidden, config.embedding_dim],
                   activation="swish")
    return PretrainedEmbedding(base, embedder, indicator)


def pretrain_acl(data: Any, observation_space: spaces.Space, action_space: spaces.Box,
                 config: ACLConfig, base_encoder: str, indicator: slice | None,
                 seed: int, device: str | torch.device = "cpu"
                 ) -> tuple[PretrainedEmbedding, dict[str, float]]:
    """Pretrain ACL on every row of `data` (observations and actions; rewards unread).

    Args:
        data: `Transitions` (``episode_ids`` give the windows).
        observation_space: The env's (state) observation space.
        action_space: The env's action Box (actions are scaled to [-1, 1] as the learners').
        config: ACL settings.
        base_encoder: The encoder the states pass through first, by name (fitted to the data
            when it is fitted to data, as `baselines.learners.multitask.fit_encoder` does).
        indicator: The observation's task-indicator slice, or None.
        seed: Seeds the init and every draw (a torch generator of its own, whatever the
            global RNG's state), so the same seed gives the same embedding; the global RNG is
            left as it was found (module construction draws from it).
        device: torch device of the model and the data's states during pretraining (and of
            the returned embedding).

    Returns:
        The frozen embedding and the final step's scalars (``acl/loss``, ``acl/accuracy``, the
        mean loss of the last 10% of steps ``acl/loss_final``).

    Raises:
        ValueError: Image observations (ACL here reads states), or episodes not contiguous.
    """
    with torch.random.fork_rng(devices=[]):
        return _pretrain(data, observation_space, action_space, config, base_encoder, indicator,
                         seed, device)


def _pretrain(data: Any, observation_space: spaces.Space, action_space: spaces.Box,
              config: ACLConfig, base_encoder: str, indicator: slice | None, seed: int,
              device: str | torch.device) -> tuple[PretrainedEmbedding, dict[str, float]]:
    layout = untrained_embedding(observation_space, config, base_encoder, indicator)
    base = layout.base  # identity or standardize: no parameters, nothing drawn
    fit = getattr(base, "fit", None)
    if fit is not None:
        fit(data.observations, keep=indicator)
    base = base.to(device)
    with torch.no_grad():  # (N, d): what the embedder reads, the indicator columns removed
        states = base(as_tensors(data.observations, np.float32, device)).index_select(
            1, layout.state_columns.to(device))
    g = torch.Generator().manual_seed(seed)
    actions = torch.from_numpy(np.ascontiguousarray(
        ActionScaler(action_space).to_unit(np.asarray(data.actions, np.float32)),
        np.float32)).to(device)
    model = ACLModel(states.shape[1], actions.shape[1], config, g).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    windows = Windows(data.episode_ids, config.window)
    info: dict[str, Tensor] = {}
    tail: list[float] = []
    for step in range(config.steps):
        ends = torch.randint(windows.n, (config.batch_size,), generator=g).numpy()
        rows, inside = windows.rows(ends)
        rows_t, inside_t = torch.from_numpy(rows).to(device), torch.from_numpy(inside).to(device)
        a = actions[rows_t] * inside_t[..., None]
        loss, info = model.loss(states[rows_t], a, g)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if step >= config.steps - max(1, config.steps // 10):
            tail.append(float(loss.detach()))
    model.eval()
    out = {k: float(v) for k, v in info.items()}
    if tail:
        out["acl/loss_final"] = float(np.mean(tail))
    return PretrainedEmbedding(base, model.embedder, indicator).to(device), out
