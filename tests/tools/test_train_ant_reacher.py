"""The goal-reacher trainer: a killed run resumes equal to an uninterrupted one; spec; publish."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from tool_modules import tool_module

from benchmark.configs import ConfigFileError
from benchmark.envs.antmaze import ant

ROOT = Path(__file__).resolve().parents[2]
ARTIFACT = ROOT / "datasets" / "antmaze" / "ant-goal-reacher-v1"

# A few hundred steps: 60 random, then one update per step; episodes of at most 40 steps, so the
# checkpoints (>= every 50 steps) and evaluations (>= every 100) fall at episode ends in between.
TINY = """
id = "antmaze/ant-goal-reacher-v1"
[training]
total_steps = 240
random_steps = 60
batch_size = 32
checkpoint_every = 50
eval_every = 100
eval_episodes = 1
[training.task]
goal_steps = 20
episode_steps = 40
[training.sac]
hidden_dims = [32, 32]
"""
VOLATILE = ("wall_s", "steps_per_s")  # timings: the only fields that may differ between runs


@pytest.fixture(scope="module")
def tool():
    with tool_module("train_ant_reacher") as module:
        yield module


def _spec(tool, tmp_path, text=TINY):
    path = tmp_path / "policy.toml"
    path.write_text(text)
    return tool.read_spec(path)


def _curve(run_dir):
    records = [json.loads(x) for x in (run_dir / "curve.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in records]


def _assert_same_state(a, b):
    sa, sb = a.learner.state_dict(), b.learner.state_dict()
    for key in ("encoder", "critic", "target_critic", "actor"):
        for name, tensor in sa[key].items():
            assert torch.equal(tensor, sb[key][name]), (key, name)
    assert torch.equal(sa["generator"], sb["generator"])
    assert torch.equal(sa["act_generator"], sb["act_generator"])
    assert torch.equal(sa["log_alpha"], sb["log_alpha"])
    for group_a, group_b in zip(sa["optimizer"]["state"].values(),
                                sb["optimizer"]["state"].values(), strict=True):
        for name in group_a:
            assert torch.equal(group_a[name], group_b[name]), name
    assert (a.step, a.episode, a.buffer.rows) == (b.step, b.episode, b.buffer.rows)
    for name, values in a.buffer.data.items():
        assert np.array_equal(values, b.buffer.data[name]), name
    assert a.rng.bit_generator.state == b.rng.bit_generator.state


class Killed(Exception):
    """Stands for SIGKILL: nothing of the trainer runs after it."""


def _kill_in_env_step(tool, monkeypatch):
    """The ant env dies at its 170th step (training and evaluation envs together)."""
    calls = {"n": 0}
    step = tool.AntGoalEnv.step

    def dying(self, action):
        calls["n"] += 1
        if calls["n"] == 170:
            raise Killed
        return step(self, action)

    monkeypatch.setattr(tool.AntGoalEnv, "step", dying)


def _kill_between_chunk_and_checkpoint(tool, monkeypatch):
    """The second checkpoint dies after its buffer chunk and curve line, before checkpoint.pt."""
    calls = {"n": 0}
    write = tool.write_atomic

    def dying(path, data):
        if Path(path).name == tool.CHECKPOINT:
            calls["n"] += 1
            if calls["n"] == 2:
                raise Killed
        return write(path, data)

    monkeypatch.setattr(tool, "write_atomic", dying)


@pytest.mark.parametrize("kill", [_kill_in_env_step, _kill_between_chunk_and_checkpoint])
def test_a_killed_run_resumes_and_equals_an_uninterrupted_one(tool, tmp_path, monkeypatch, kill):
    spec = _spec(tool, tmp_path)
    quiet = lambda message: None  # noqa: E731
    whole = tool.Trainer(spec, tmp_path / "whole", log=quiet)
    assert whole.train()

    kill(tool, monkeypatch)
    dead = tool.Trainer(spec, tmp_path / "killed", log=quiet)
    with pytest.raises(Killed):
        dead.train()
    monkeypatch.undo()
    saved = torch.load(tmp_path / "killed" / tool.CHECKPOINT, weights_only=True)
    assert 0 < saved["step"] < dead.step < spec.training.total_steps  # work was lost past it
    lines = (tmp_path / "killed" / "curve.jsonl").read_text().splitlines()
    chunks = sorted(p.name for p in (tmp_path / "killed" / "buffer").glob("*.npz"))
    if kill is _kill_between_chunk_and_checkpoint:  # leftovers the resume must drop
        assert len(lines) > saved["curve_lines"]
        assert int(chunks[-1].split("-")[0]) >= saved["rows"]

    resumed = tool.Trainer(spec, tmp_path / "killed", log=quiet)
    assert resumed.step == saved["step"]
    assert resumed.train()
    _assert_same_state(whole, resumed)
    assert _curve(tmp_path / "whole") == _curve(tmp_path / "killed")

    # Published twice from equal runs: the same bytes; the library's reacher is the learner's.
    for trainer, name in ((whole, "a"), (resumed, "b")):
        trainer.publish(tmp_path / name)
    digests = [json.loads((tmp_path / n / "manifest.json").read_text())["files"][0]["sha256"]
               for n in "ab"]
    assert digests[0] == digests[1]
    reacher = ant.GoalReacher.load(tmp_path / "a")
    obs = np.random.default_rng(0).standard_normal((64, ant.OBS_DIM)).astype(np.float32)
    np.testing.assert_allclose(reacher.act(obs), whole.learner.act(obs), atol=1e-5)


def test_a_changed_spec_does_not_resume_an_old_run(tool, tmp_path):
    spec = _spec(tool, tmp_path)
    tool.Trainer(spec, tmp_path / "run", log=lambda m: None).train(stop_at=1)
    changed = _spec(tool, tmp_path, TINY.replace("batch_size = 32", "batch_size = 16"))
    with pytest.raises(ValueError, match="another config"):
        tool.Trainer(changed, tmp_path / "run")


def test_a_published_policy_with_wrong_bytes_is_refused(tool, tmp_path):
    spec = _spec(tool, tmp_path, TINY.replace("total_steps = 240", "total_steps = 70"))
    trainer = tool.Trainer(spec, tmp_path / "run", log=lambda m: None)
    assert trainer.train()
    trainer.publish(tmp_path / "out")
    ant.GoalReacher.load(tmp_path / "out")
    weights = tmp_path / "out" / ant.POLICY_FILE
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 1  # one bit inside the weights
    weights.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256"):
        ant.GoalReacher.load(tmp_path / "out")


def test_the_alive_bonus_is_learned_on_steps_that_do_not_fall_and_not_reported(tool, tmp_path):
    # Random actions only (no update), so both runs walk the same steps; a random ant falls
    # within a few hundred (v1's first 20k steps: 230 episodes, all ended by a fall).
    text = TINY.replace("total_steps = 240", "total_steps = 400").replace(
        "random_steps = 60", "random_steps = 400").replace("episode_steps = 40",
                                                           "episode_steps = 400")
    runs = {}
    for bonus in (0.0, 1.0):
        spec = _spec(tool, tmp_path, text.replace("[training]\n",
                                                  f"[training]\nalive_bonus = {bonus}\n"))
        assert spec.training.alive_bonus == bonus
        runs[bonus] = tool.Trainer(spec, tmp_path / f"run{bonus}", log=lambda m: None)
        assert runs[bonus].train()
    plain, bonus = (runs[b].buffer.data for b in (0.0, 1.0))
    rows = runs[0.0].buffer.rows
    fell = plain["terminated"][:rows] == 1.0
    assert fell.any() and (~fell).any()
    np.testing.assert_array_equal(bonus["observations"][:rows], plain["observations"][:rows])
    np.testing.assert_allclose(bonus["rewards"][:rows], plain["rewards"][:rows] + ~fell, atol=1e-6)
    assert _curve(tmp_path / "run0.0")[-1]["train"] == _curve(tmp_path / "run1.0")[-1]["train"]


@pytest.mark.parametrize("bad, match", [
    ("[training.sac]\nhiden_dims = [32]", "no field 'hiden_dims'"),
    ("[training]\nbatch_size = 2.5", "batch_size"),
    ("[training.task]\ngoal_distance = [6.0, 2.0]", "goal"),
    ("[extra]\nx = 1", "unknown"),
])
def test_the_spec_rejects_typos_and_wrong_values(tool, tmp_path, bad, match):
    with pytest.raises((ConfigFileError, ValueError), match=match):
        _spec(tool, tmp_path, 'id = "antmaze/ant-goal-reacher-v1"\n' + bad)


def test_the_artifact_spec_is_valid_and_documented(tool):
    spec = tool.read_spec(ARTIFACT / tool.SPEC_FILE)
    assert spec.id == "antmaze/ant-goal-reacher-v1" == ant.REACHER_ID
    assert spec.training.total_steps == 400_000
    assert (ARTIFACT / "card.md").is_file()
    manifest = ARTIFACT / ant.MANIFEST_FILE
    if manifest.is_file():  # published: the spec may not change any more (bump the version)
        assert json.loads(manifest.read_text())["spec_hash"] == spec.hash
        ant.GoalReacher.load(ARTIFACT)
