"""The fused CQL learner: trains, equals the plain formulation, weights, determinism, state."""

import importlib.util
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from baselines.learners.cql import CQL, Config

OBS, ACT, B = 7, 3, 32
SMALL = Config(hidden_dims=(32, 32, 32), num_samples=4)


def _reference_module():
    path = Path(__file__).resolve().parents[2] / "perf" / "bench_cql.py"
    spec = importlib.util.spec_from_file_location("bench_cql", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _batch(seed=0, b=B, weights=False):
    g = torch.Generator().manual_seed(seed)
    batch = {
        "observations": torch.randn(b, OBS, generator=g),
        "actions": torch.rand(b, ACT, generator=g) * 2 - 1,
        "rewards": (torch.rand(b, generator=g) < 0.3).float(),
        "next_observations": torch.randn(b, OBS, generator=g),
        "terminated": (torch.rand(b, generator=g) < 0.1).float(),
    }
    if weights:
        batch["weights"] = torch.rand(b, generator=g)
    return batch


def _args(learner, batch, noise):
    b = batch["observations"].shape[0]
    w = batch.get("weights", torch.ones(b))
    return (batch["observations"], batch["actions"], batch["rewards"], batch["next_observations"],
            batch["terminated"], w, noise, torch.tensor(0.0))


def _train(learner, n, seed=0):
    info = {}
    for i in range(n):
        info = learner.update(_batch(seed + i))
    return info


def test_a_few_hundred_updates_stay_finite():
    for cfg in (SMALL, replace(SMALL, lagrange=True, auto_entropy=True, bc_steps=50)):
        learner = CQL(OBS, ACT, cfg, seed=0)
        for i in range(200):
            info = learner.update(_batch(i % 8, weights=i % 2 == 0))
            assert all(math.isfinite(v) for v in info.values()), (i, info)
        assert {"critic/td_loss", "critic/cql_gap", "critic/q_mean", "actor/loss",
                "actor/entropy"} <= info.keys()
        a = learner.act(np.zeros(OBS, np.float32))
        assert a.shape == (ACT,) and np.all(np.abs(a) <= 1)
        a = learner.act(np.zeros((5, OBS), np.float32), deterministic=False)
        assert a.shape == (5, ACT) and np.all(np.abs(a) <= 1)
        q = learner.q_values(_batch()["observations"], _batch()["actions"])
        assert q.shape == (B,) and not q.requires_grad and torch.isfinite(q).all()


@pytest.mark.parametrize("weights", [False, True])
def test_fused_ensemble_equals_reference_formulation(weights):
    """Same weights, same noise: the one-pass ensemble and per-critic, per-source code agree."""
    learner = CQL(OBS, ACT, SMALL, seed=3)
    _train(learner, 5, seed=100)  # move away from the init so targets and critics differ
    ref = _reference_module().ReferenceCQL.from_learner(learner)
    batch = _batch(7, weights=weights)
    noise = learner.sample_noise(B)

    loss, info = learner.losses(*_args(learner, batch, noise))
    ref_actor, ref_critic, ref_info = ref.losses(batch, noise)
    torch.testing.assert_close(loss, ref_actor + ref_critic, rtol=1e-5, atol=1e-5)
    for key in ("critic/td_loss", "critic/cql_gap", "actor/loss"):
        torch.testing.assert_close(info[key], ref_info[key].detach(), rtol=1e-5, atol=1e-5)
    q = learner.q_values(batch["observations"], batch["actions"])
    q_ref = torch.min(ref.critic_1(batch["observations"], batch["actions"]),
                      ref.critic_2(batch["observations"], batch["actions"]))
    torch.testing.assert_close(q, q_ref.detach(), rtol=1e-5, atol=1e-5)

    # The gradients too: one backward of the summed loss gives each network its own loss's gradient.
    learner.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    actor_grads = torch.autograd.grad(ref_actor, list(ref.actor.parameters()), retain_graph=True)
    critic_params = [*ref.critic_1.parameters(), *ref.critic_2.parameters()]
    critic_grads = dict(zip(critic_params, torch.autograd.grad(ref_critic, critic_params),
                            strict=True))
    for mine, theirs in zip(learner.actor.parameters(), actor_grads, strict=True):
        torch.testing.assert_close(mine.grad, theirs, rtol=1e-4, atol=1e-5)
    for e, net in enumerate((ref.critic_1, ref.critic_2)):
        for layer, w, b in zip(net.net[::2], learner.critic.weights, learner.critic.biases,
                               strict=True):
            torch.testing.assert_close(w.grad[e].T, critic_grads[layer.weight],
                                       rtol=1e-4, atol=1e-5)
            torch.testing.assert_close(b.grad[e, 0], critic_grads[layer.bias], rtol=1e-4, atol=1e-5)


def test_zero_weight_removes_a_sample():
    learner = CQL(OBS, ACT, SMALL, seed=1)
    batch = _batch(2, weights=True)
    batch["weights"][:5] = 0.0
    other = {k: v.clone() for k, v in batch.items()}
    for key in ("observations", "next_observations"):
        other[key][:5] = 100.0 * torch.randn(5, OBS)
    other["actions"][:5] = -other["actions"][:5]
    other["rewards"][:5] = 50.0
    noise = learner.sample_noise(B)

    def grads(b):
        learner.optimizer.zero_grad(set_to_none=True)
        loss, _ = learner.losses(*_args(learner, b, noise))
        loss.backward()
        return [p.grad.clone() for p in [*learner.critic.parameters(), *learner.actor.parameters()]]

    for g1, g2 in zip(grads(batch), grads(other), strict=True):
        torch.testing.assert_close(g1, g2, rtol=1e-5, atol=1e-6)
    # ... and is not a no-op when the weight is 1
    other["weights"][:5] = 1.0
    pairs = zip(grads(batch), grads(other), strict=True)
    assert any(not torch.allclose(g1, g2) for g1, g2 in pairs)


def test_same_seed_same_parameters():
    a, b, c = (CQL(OBS, ACT, SMALL, seed=s) for s in (5, 5, 6))
    for learner in (a, b, c):
        _train(learner, 20)
    pa, pb, pc = (torch.cat([p.flatten() for p in [*x.critic.parameters(), *x.actor.parameters()]])
                  for x in (a, b, c))
    assert torch.equal(pa, pb)
    assert not torch.allclose(pa, pc)


def test_state_dict_round_trip(tmp_path):
    a = CQL(OBS, ACT, SMALL, seed=0)
    _train(a, 10)
    torch.save(a.state_dict(), tmp_path / "cql.pt")
    b = CQL(OBS, ACT, SMALL, seed=123)
    b.load_state_dict(torch.load(tmp_path / "cql.pt"))  # weights_only (the default) suffices
    info_a, info_b = _train(a, 5, seed=50), _train(b, 5, seed=50)  # resumes bit for bit
    assert info_a == info_b
    for pa, pb in zip(a.target_critic.parameters(), b.target_critic.parameters(), strict=True):
        assert torch.equal(pa, pb)
    with pytest.raises(ValueError, match="config"):
        CQL(OBS, ACT, replace(SMALL, cql_alpha=5.0)).load_state_dict(a.state_dict())


def test_a_state_saved_before_a_field_existed_still_loads():
    # An interrupted run's checkpoint from before reward_shift / reward_scale (IMPLIED_FIELDS,
    # benchmark.agent) resumes in a learner that has them at their implied values, not elsewhere.
    a = CQL(OBS, ACT, SMALL)
    a.update(_batch())
    state = a.state_dict()
    for key in ("reward_shift", "reward_scale", "encoder"):
        del state["config"][key]
    b = CQL(OBS, ACT, SMALL)
    b.load_state_dict(state)
    assert all(torch.equal(x, y) for x, y in zip(a.actor.parameters(), b.actor.parameters(),
                                                   strict=True))
    with pytest.raises(ValueError, match="config mismatch"):
        CQL(OBS, ACT, replace(SMALL, reward_scale=4.0)).load_state_dict(state)


def test_bfloat16_matmuls_stay_close_to_float32():
    a = CQL(OBS, ACT, SMALL, seed=0)
    b = CQL(OBS, ACT, replace(SMALL, critic_matmul_dtype="bfloat16"), seed=0)
    batch, noise = _batch(), a.sample_noise(B)
    la, _ = a.losses(*_args(a, batch, noise))
    lb, _ = b.losses(*_args(b, batch, noise))
    torch.testing.assert_close(la, lb, rtol=2e-2, atol=2e-2)


def test_compile_failure_falls_back_to_eager(monkeypatch):
    def broken_compile(fn, **kwargs):
        def call(*args):
            raise RuntimeError("no compiler here")
        return call

    monkeypatch.setattr(torch, "compile", broken_compile)
    learner = CQL(OBS, ACT, replace(SMALL, compile=True), seed=0)
    eager = CQL(OBS, ACT, SMALL, seed=0)
    with pytest.warns(UserWarning, match="using eager"):
        info = learner.update(_batch())
    assert info == eager.update(_batch())
    assert learner._compiled is None


def test_observation_space_goes_through_the_encoder():
    """A Box space and its size build the same learner; a (d, 1) Box is flattened by identity."""
    import gymnasium as gym

    box = gym.spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
    column = gym.spaces.Box(-np.inf, np.inf, (OBS, 1), np.float32)
    a, b, c = CQL(OBS, ACT, SMALL, seed=2), CQL(box, ACT, SMALL, seed=2), CQL(column, ACT, SMALL,
                                                                            seed=2)
    assert a.obs_dim == b.obs_dim == c.obs_dim == OBS
    batches = [_batch(i) for i in range(3)]
    cols = [{k: v.unsqueeze(-1) if k.endswith("observations") else v for k, v in x.items()}
            for x in batches]
    assert ([a.update(x) for x in batches] == [b.update(x) for x in batches]
            == [c.update(x) for x in cols])
    obs = np.random.default_rng(0).normal(size=(4, OBS)).astype(np.float32)
    np.testing.assert_array_equal(a.act(obs), c.act(obs[..., None]))
    np.testing.assert_array_equal(a.act(obs[0]), c.act(obs[0, :, None]))


def test_the_matmul_dtype_is_the_configs_never_the_machines(monkeypatch):
    from benchmark import numerics

    # The hardware's bf16 support must not change what a config trains with (issue 44).
    for flags in ("avx512f", "avx512f avx512_bf16", "amx_bf16"):
        ident = {**numerics.cpu_identity(), "flags": flags}
        monkeypatch.setattr(numerics, "cpu_identity", lambda i=ident: i)
        for name, want in (("float32", torch.float32), ("bfloat16", torch.bfloat16)):
            learner = CQL(6, 2, Config(hidden_dims=(16,), num_samples=2,
                                       critic_matmul_dtype=name))
            assert learner.critic.hidden_dtype == want
    for bad in ("auto", "fp8"):
        with pytest.raises(ValueError, match=f"critic_matmul_dtype '{bad}'"):
            CQL(6, 2, Config(critic_matmul_dtype=bad))


def test_the_reward_transform_is_cqls_antmaze_reward_and_off_by_default():
    """``(r - reward_shift) * reward_scale`` trains exactly as rewards transformed beforehand."""
    shifted = CQL(OBS, ACT, replace(SMALL, reward_shift=0.5, reward_scale=4.0), seed=4)
    plain = CQL(OBS, ACT, SMALL, seed=4)
    for i in range(5):
        batch = _batch(i)
        info = shifted.update(batch)
        want = plain.update({**batch, "rewards": (batch["rewards"] - 0.5) * 4.0})
        assert info == want
    pa, pb = (torch.cat([p.flatten() for p in x.critic.parameters()]) for x in (shifted, plain))
    assert torch.equal(pa, pb)
    untouched = CQL(OBS, ACT, SMALL, seed=4)
    assert untouched.update(_batch(0)) != CQL(OBS, ACT, replace(
        SMALL, reward_shift=0.5, reward_scale=4.0), seed=4).update(_batch(0))


def test_the_reward_transform_keeps_earlier_config_hashes():
    from benchmark.agent import config_hash

    assert config_hash(SMALL) == config_hash(replace(SMALL, reward_shift=0.0, reward_scale=1.0))
    assert config_hash(SMALL) != config_hash(replace(SMALL, reward_scale=4.0))


def test_an_absorbing_row_is_valued_as_reward_zero_forever():
    """A row into a failure state: r + gamma (0 - shift) scale / (1 - gamma), no bootstrap; a
    terminated row stays terminated; no flags trains as without the key."""
    config = replace(SMALL, reward_shift=0.5, reward_scale=4.0)
    base = {**_batch(0), "rewards": torch.zeros(B), "terminated": torch.zeros(B)}
    info = CQL(OBS, ACT, config, seed=4).update({**base, "absorbing": torch.ones(B)})
    assert info["critic/target_mean"] == pytest.approx(-2.0 + 0.99 * (-2.0 / 0.01), rel=1e-6)
    ended = {**base, "rewards": torch.ones(B), "terminated": torch.ones(B)}
    info = CQL(OBS, ACT, config, seed=4).update({**ended, "absorbing": torch.ones(B)})
    assert info["critic/target_mean"] == pytest.approx(2.0)
    none = CQL(OBS, ACT, config, seed=4).update({**base, "absorbing": torch.zeros(B)})
    assert none == CQL(OBS, ACT, config, seed=4).update(base)
    assert none["critic/target_mean"] != pytest.approx(-200.0, abs=1.0)
