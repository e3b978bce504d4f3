"""The RCE learner is the conservative actor-critic core with RCE's losses."""

from dataclasses import replace

import pytest
import torch

from baselines.learners.cql import CQL
from baselines.learners.cql import Config as CQLConfig
from baselines.learners.rce import RCE, Config

OBS, ACT, B, S = 7, 3, 16, 8
SMALL = Config(cql=CQLConfig(hidden_dims=(32, 32), num_samples=4))


def _batch(seed=0):
    g = torch.Generator().manual_seed(seed)
    return {"observations": torch.randn(B, OBS, generator=g),
            "actions": torch.rand(B, ACT, generator=g) * 2 - 1,
            "next_observations": torch.randn(B, OBS, generator=g),
            "future_observations": torch.randn(B, OBS, generator=g),
            "success_observations": torch.randn(S, OBS, generator=g)}


def _args(learner, batch):
    noise = learner.sample_noise(B, S)
    return (batch["observations"], batch["actions"], batch["next_observations"],
            batch["future_observations"], batch["success_observations"], noise)


def test_shares_the_cql_core_networks_and_optimizer():
    rce, cql = RCE(OBS, ACT, SMALL, seed=3), CQL(OBS, ACT, SMALL.cql, seed=3)
    for a, b in zip([*rce.critic.parameters(), *rce.actor.parameters()],
                    [*cql.critic.parameters(), *cql.actor.parameters()], strict=True):
        assert torch.equal(a, b)  # same seed, same construction
    assert rce.optimizer.defaults.get("fused") == cql.optimizer.defaults.get("fused")
    assert [g["lr"] for g in rce.optimizer.param_groups] == [3e-4, 3e-4]


def test_bfloat16_critic_path_reaches_rce_through_the_nesting():
    bf = replace(SMALL, cql=replace(SMALL.cql, critic_matmul_dtype="bfloat16"))
    a, b = RCE(OBS, ACT, SMALL, seed=0), RCE(OBS, ACT, bf, seed=0)
    assert b.critic.hidden_dtype == torch.bfloat16
    batch = _batch()
    la, _ = a.losses(*_args(a, batch))
    lb, _ = b.losses(*_args(b, batch))
    assert not torch.equal(la, lb)
    torch.testing.assert_close(la, lb, rtol=2e-2, atol=2e-2)


def test_cql_settings_rce_does_not_read_are_refused():
    for change in ({"auto_entropy": True}, {"lagrange": True}, {"entropy_coef": 0.5},
                   {"bc_steps": 10}):
        with pytest.raises(ValueError, match="RCE does not use"):
            RCE(OBS, ACT, replace(SMALL, cql=replace(SMALL.cql, **change)))


def test_trains_finite_and_resumes_bit_for_bit(tmp_path):
    a = RCE(OBS, ACT, SMALL, seed=0)
    for i in range(50):
        info = a.update(_batch(i))
        assert all(torch.isfinite(torch.tensor(v)) for v in info.values()), info
    torch.save(a.state_dict(), tmp_path / "rce.pt")
    b = RCE(OBS, ACT, SMALL, seed=5)
    b.load_state_dict(torch.load(tmp_path / "rce.pt"))
    assert [a.update(_batch(i)) for i in range(3)] == [b.update(_batch(i)) for i in range(3)]
    with pytest.raises(ValueError, match="config"):
        RCE(OBS, ACT, replace(SMALL, n_step=3)).load_state_dict(a.state_dict())
