"""Sharing rules: how much of other tasks' data each task trains on, and with what weight.

A rule fixes ``shared_fraction`` (the share of each task's rows in a batch that come from other
tasks, relabeled to it) and computes per-row weights in [0, 1] that the CQL learner applies to
critic AND actor losses (data-sharing paper, Sec. 4.3: "applied to both critic and actor").

- `NoSharing` - no shared rows (No Sharing).
- `ShareAll` - half the rows shared, all with weight 1 (Sharing All, UDS).
- `ConservativeWeight` - half shared, each shared row weighted sigma(Delta / tau) with
  Delta(s, a; j -> i) = Q(s, a, i) - P_k%{Q(s', a', i) : (s', a') ~ D_i} (Eq. 2) and tau a running
  average of |Delta| (CDS, CUDS, Sec. 4.3); own rows keep weight 1.
- `Pooled` - no split by task at all: rows drawn uniformly from the whole dataset, weight 1 (the
  example-based setting, where the unlabeled data does not say which task collected a row).

Decisions (the papers do not give them): k = 50 (the median of the task's own
Q-values in the batch), tau = exponential moving average (momentum 0.99) of the batch mean |Delta|
over shared rows - |Delta| rather than Delta, because a running average of the signed Delta can be
zero or negative and would flip or blow up the sigmoid.
"""

from __future__ import annotations

from typing import Any, Protocol

import torch
from torch import Tensor


class SharingRule(Protocol):
    """What the multi-task agent asks of a sharing rule."""

    shared_fraction: float | None
    """Share of each task's batch rows drawn from other tasks' data; None: no split by task,
    rows uniform over the whole dataset (`Pooled`)."""

    def weights(self, q_values: Any, own: Tensor, num_tasks: int) -> Tensor | None:
        """Per-row weights in [0, 1] for a task-blocked batch, or None for all ones.

        Args:
            q_values: A callable ``() -> Tensor (B,)`` giving min_e Q(s, a, target) of the rows
                (called only by rules that need it).
            own: (B,) bool, row collected for its target task.
            num_tasks: K; the batch is K equal blocks, one per target task, own rows first.
        """

    def state_dict(self) -> dict[str, Any]:
        """Running statistics."""

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`."""


class _Unweighted:
    shared_fraction: float | None = 0.0

    def weights(self, q_values: Any, own: Tensor, num_tasks: int) -> Tensor | None:
        """No weights (all ones)."""
        return None

    def state_dict(self) -> dict[str, Any]:
        """Nothing to save."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore."""


class NoSharing(_Unweighted):
    """Every task trains on its own data only."""

    shared_fraction = 0.0


class ShareAll(_Unweighted):
    """Every task's batch is half its own rows, half other tasks' rows relabeled to it."""

    def __init__(self, shared_fraction: float = 0.5):
        if not 0.0 < shared_fraction < 1.0:
            raise ValueError("shared_fraction must be in (0, 1)")
        self.shared_fraction = shared_fraction


class Pooled(_Unweighted):
    """One unlabeled pool: every row drawn uniformly from the whole dataset, whatever its task.

    The example-based setting (CEBORL, ORIL, d-CQL, its RCE): the data's task of origin is not
    information the method has, so rows are not split into own and shared; a row's share of the
    batch is its share of the dataset. Weight 1 everywhere.
    """

    shared_fraction = None


def percentile_threshold(q_own: Tensor, percentile: float) -> Tensor:
    """P_k% of each task's own Q-values: q_own (K, n) -> (K, 1) (linear interpolation)."""
    return torch.quantile(q_own, percentile / 100.0, dim=1, keepdim=True)


def sharing_weight(delta: Tensor, tau: Tensor | float) -> Tensor:
    """The sharing weight w = sigma(Delta / tau) (data-sharing paper Sec. 4.3, after CDS)."""
    return torch.sigmoid(delta / tau)


class RunningScale:
    """tau: exponential moving average of the mean |Delta|, seeded by the first batch."""

    def __init__(self, momentum: float = 0.99, floor: float = 1e-6):
        self.momentum, self.floor = momentum, floor
        self.value: float | None = None

    def update(self, delta: Tensor) -> float:
        """Fold in a batch of Delta and return the new tau."""
        x = float(delta.abs().mean()) if delta.numel() else 0.0
        self.value = x if self.value is None else self.momentum * self.value + (
            1.0 - self.momentum) * x
        return max(self.value, self.floor)


class ConservativeWeight:
    """CDS / CUDS: shared rows weighted sigma(Delta / tau) (Eq. 2 and Sec. 4.3).

    Args:
        percentile: k of P_k% (0-100).
        tau_momentum: Momentum of the running average that sets tau.
        shared_fraction: Share of each task's rows drawn from other tasks.
    """

    def __init__(self, percentile: float = 50.0, tau_momentum: float = 0.99,
                 shared_fraction: float = 0.5):
        if not 0.0 <= percentile <= 100.0:
            raise ValueError("percentile must be in [0, 100]")
        if not 0.0 < shared_fraction < 1.0:
            raise ValueError("shared_fraction must be in (0, 1)")
        self.percentile, self.shared_fraction = percentile, shared_fraction
        self.tau = RunningScale(tau_momentum)
        self.last: dict[str, float] = {}

    def weights(self, q_values: Any, own: Tensor, num_tasks: int) -> Tensor:
        """1 on own rows, sigma(Delta / tau) on shared rows."""
        q = q_values().reshape(num_tasks, -1)  # (K, n): block t = rows trained for task t
        own_b = own.reshape(num_tasks, -1)
        n_own = int(own_b[0].sum())
        if not (own_b[:, :n_own].all() and not own_b[:, n_own:].any()):
            raise ValueError("batch is not task-blocked with own rows first")
        delta = q[:, n_own:] - percentile_threshold(q[:, :n_own], self.percentile)
        tau = self.tau.update(delta)
        w_shared = sharing_weight(delta, tau)
        w = torch.cat([torch.ones_like(q[:, :n_own]), w_shared], dim=1).reshape(-1)
        self.last = {"sharing/tau": tau, "sharing/delta_mean": float(delta.mean()),
                     "sharing/weight_shared_mean": float(w_shared.mean())}
        return w

    def state_dict(self) -> dict[str, Any]:
        """The running tau."""
        return {"tau": self.tau.value}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the running tau."""
        self.tau.value = state["tau"]
