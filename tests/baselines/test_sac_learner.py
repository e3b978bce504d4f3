"""The SAC learner (online, on CQL's actor-critic core): learns, tunes alpha, determinism, state."""

import io
import math
from dataclasses import replace

import numpy as np
import torch

from baselines.learners.sac import SAC, Config

OBS, ACT, B = 5, 2, 64
SMALL = Config(hidden_dims=(64, 64))


def _bandit_batch(rng, target):
    """One-step task (discount 0): reward -|a - target|^2, actions uniform."""
    actions = rng.uniform(-1, 1, (B, ACT)).astype(np.float32)
    return {"observations": rng.standard_normal((B, OBS)).astype(np.float32),
            "actions": actions,
            "rewards": -np.sum((actions - target) ** 2, axis=1).astype(np.float32),
            "next_observations": rng.standard_normal((B, OBS)).astype(np.float32),
            "terminated": np.ones(B, np.float32)}


def test_learns_the_best_action_of_a_bandit():
    target = np.array([0.5, -0.3], np.float32)
    learner = SAC(OBS, ACT, replace(SMALL, discount=0.0, actor_lr=3e-3, critic_lr=3e-3), seed=0)
    rng = np.random.default_rng(0)
    for _ in range(300):
        info = learner.update(_bandit_batch(rng, target))
    assert all(math.isfinite(v) for v in info.values())
    assert {"critic/loss", "actor/loss", "actor/entropy", "alpha/entropy_coef"} <= set(info)
    actions = learner.act(rng.standard_normal((32, OBS)).astype(np.float32))
    assert np.abs(actions.mean(0) - target).max() < 0.15, actions.mean(0)


def test_alpha_follows_the_target_entropy():
    rng = np.random.default_rng(0)
    alphas = {}
    for target_entropy in (-50.0, 50.0):  # far below / above any tanh-Gaussian's entropy
        learner = SAC(OBS, ACT, replace(SMALL, target_entropy=target_entropy), seed=0)
        for _ in range(50):
            info = learner.update(_bandit_batch(rng, np.zeros(ACT)))
        alphas[target_entropy] = info["alpha/entropy_coef"]
    assert alphas[-50.0] < 1.0 < alphas[50.0]


def test_the_backup_carries_the_entropy_term():
    """With alpha fixed high and no reward, the soft target is -gamma alpha log pi > 0."""
    learner = SAC(OBS, ACT, replace(SMALL, initial_entropy_coef=10.0, alpha_lr=0.0), seed=0)
    batch = _bandit_batch(np.random.default_rng(0), np.zeros(ACT))
    batch |= {"rewards": np.zeros(B, np.float32), "terminated": np.zeros(B, np.float32)}
    with torch.no_grad():
        q_next = learner.target_critic(torch.as_tensor(batch["next_observations"]),
                                       torch.zeros(B, 1, ACT)).amin(0).mean().item()
    info = learner.update(batch)
    # entropy of a near-uniform tanh-Gaussian on [-1, 1]^2 is positive; alpha 10 dominates Q'.
    assert info["critic/target_mean"] > 0.99 * q_next + 1.0


def test_same_seed_same_updates_and_state_round_trip():
    def run(learner, n, seed):
        rng = np.random.default_rng(seed)
        return [learner.update(_bandit_batch(rng, np.zeros(ACT))) for _ in range(n)]

    a, b = SAC(OBS, ACT, SMALL, seed=3), SAC(OBS, ACT, SMALL, seed=3)
    assert run(a, 20, 0) == run(b, 20, 0)
    c = SAC(OBS, ACT, SMALL, seed=99)
    saved = io.BytesIO()  # through bytes, as a checkpoint: no tensor shared with `a`
    torch.save(a.state_dict(), saved)
    saved.seek(0)
    c.load_state_dict(torch.load(saved, weights_only=True))
    obs = np.zeros((4, OBS), np.float32)
    assert run(a, 10, 1) == run(c, 10, 1)
    assert np.array_equal(a.act(obs, deterministic=False), c.act(obs, deterministic=False))
    assert not np.array_equal(SAC(OBS, ACT, SMALL, seed=4).act(obs), SAC(OBS, ACT, SMALL,
                                                                         seed=3).act(obs))
