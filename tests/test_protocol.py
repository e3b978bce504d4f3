import dataclasses

import pytest

from benchmark import protocol


def test_example_based_paper_protocol_arithmetic():
    p = protocol.get("multimodal", "paper")
    assert p.train_steps == 500_000 and p.checkpoint_every == 5_000
    assert len(p.checkpoint_steps) == 100
    assert p.checkpoint_steps[0] == 5_000 and p.checkpoint_steps[-1] == 500_000
    # "the final five policy checkpoints of each random seed for ten episodes each"
    assert p.scored_steps == (480_000, 485_000, 490_000, 495_000, 500_000)
    assert p.episodes_per_score == 50
    assert len(p.seeds) == 3
    assert len(p.seeds) * p.episodes_per_score == 150  # episodes behind one task's table cell
    assert p.images and not p.multitask


def test_data_sharing_paper_protocol():
    p = protocol.get("doordrawer", "paper")
    assert p.seeds == (0, 1, 2, 3, 4, 5)
    assert p.multitask and p.tasks == ("door-open", "door-close", "drawer-open", "drawer-close")
    assert p.scored_steps == (p.train_steps,)  # final checkpoint, never the best


@pytest.mark.parametrize("suite", sorted(protocol.suites()))
@pytest.mark.parametrize("profile", protocol.PROFILES)
def test_every_protocol_is_consistent(suite, profile):
    try:
        p = protocol.get(suite, profile)
    except KeyError:
        assert profile not in protocol.suites()[suite].profiles
        # The toy suites (never in a table) lack the table profiles; only the toy suite has ci.
        assert not protocol.suites()[suite].in_tables or profile == "ci"
        return
    assert p.profile == profile and p.suite == suite
    assert p.scored_steps == p.checkpoint_steps[-p.scored_checkpoints:]
    assert p.scored_steps[-1] == p.train_steps
    assert len(p.eval_seeds) == p.eval_episodes == len(set(p.eval_seeds))
    assert min(p.eval_seeds) >= protocol.EVAL_SEED_BASE
    assert p.success_metric == protocol.ANY_STEP
    if profile != "paper" and suite != "toy":
        assert not p.images  # cpu and smoke use state observations


def test_eval_seeds_fixed_and_shared_across_profiles():
    a = protocol.get("doordrawer", "cpu").eval_seeds
    assert a == protocol.get("doordrawer", "paper").eval_seeds
    assert protocol.get("doordrawer", "smoke").eval_seeds == a[:2]


def test_protocol_hash_tracks_every_field():
    p = protocol.get("doordrawer", "cpu")
    assert p.hash == protocol.get("doordrawer", "cpu").hash
    assert dataclasses.replace(p, eval_episodes=11).hash != p.hash


def test_invalid_protocols_rejected():
    p = protocol.get("toy", "smoke")
    with pytest.raises(ValueError, match="multiple"):
        dataclasses.replace(p, train_steps=45)
    with pytest.raises(ValueError, match="scored_checkpoints"):
        dataclasses.replace(p, scored_checkpoints=5)
    with pytest.raises(ValueError, match="profile"):
        dataclasses.replace(p, profile="fast")
    with pytest.raises(KeyError, match="unknown suite .antmaze.; did you mean .antmaze-large."):
        protocol.get("antmaze", "cpu")


def test_protocol_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        protocol.get("doordrawer", "paper").train_steps = 1
