"""Train the AntMaze goal reacher with SAC and publish it as ``datasets/antmaze/<name>-vN/``.

    python tools/train_ant_reacher.py                        # antmaze/ant-goal-reacher-v1
    python tools/train_ant_reacher.py antmaze/ant-goal-reacher-v1 [--run-dir D] [--out D]
        [--stop-at STEP]

One command trains from the artifact's ``policy.toml`` (every key a field of `TrainConfig`;
unknown keys and wrong types are rejected), resumes where a killed run left off, and at the last
step publishes the policy into the artifact folder: ``policy.npz`` (the actor's weights,
byte-reproducible), ``manifest.json`` (its sha256, the network, the training's measured figures,
code, packages, hardware), ``curve.jsonl`` and ``curve.png``. Rerunning a finished run publishes
again and trains nothing. The library reads the result with
`benchmark.envs.antmaze.ant.GoalReacher.load`.

Why here and not in the library: the learner is the baselines' (`baselines.learners.sac.SAC`,
the CQL core without the conservative term: one implementation of the networks and their fast
paths), and the library never imports ``baselines/``. Like OGBench's ``data_gen_scripts/``, this
is a tool that builds a data artifact from both halves' public APIs; neither imports it. It runs
from any working directory (it puts its own checkout first on ``sys.path``).

The loop (OGBench ``main_sac.py``, SAC Table 1): ``random_steps`` uniform random actions, then
one SAC update per env step on a uniform batch of the replay buffer, the policy's samples as
actions. Every episode is reset with its own seed (``SeedSequence([seed, episode])``), so an
episode needs no saved simulator state: checkpoints are taken at episode ends, the first after
every ``checkpoint_every`` steps (an episode is at most ``task.episode_steps`` long).
Evaluation, at the first episode end after every ``eval_every`` steps, runs ``eval_episodes``
deterministic episodes (tanh of the mean) with fixed seeds on a separate env and draws nothing
from the training's generators, so it does not change training.

Resumable (the run folder, default ``runs/checkpoints/antmaze/<name>-vN/``, `benchmark.paths`):
``checkpoint.pt`` (learner: weights, optimizer, its generators, step; the trainer's generator;
counters; wall time) is replaced atomically; the replay buffer is written as append-only chunks
``buffer/<start>-<end>.npz`` of the rows added since the previous checkpoint, before it (a chunk
past the checkpoint, left by a kill between the two, is dropped on resume); ``curve.jsonl`` gets
one line per evaluation, flushed at once, and is cut back to the checkpoint's lines on resume. A
killed run resumes at its last checkpoint and then equals an uninterrupted run bit for bit on the
same machine and thread count (tests/tools/test_train_ant_reacher.py); the run's config must be
the checkpoint's (a changed spec is a new version).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import sys
import time
import tomllib
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # this checkout's code, from any working directory
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from baselines.learners import sac  # noqa: E402
from benchmark import configs, paths, provenance  # noqa: E402
from benchmark.data.download import sha256_file  # noqa: E402
from benchmark.envs.antmaze.ant import (  # noqa: E402
    ACT_DIM,
    MANIFEST_FILE,
    OBS_DIM,
    POLICY_FILE,
    REACHER_ID,
    AntGoalEnv,
    GoalTask,
)
from benchmark.files import write_atomic  # noqa: E402

SPEC_FILE = "policy.toml"
"""The training spec of a policy artifact (not ``spec.toml``: that name is a dataset's)."""
CHECKPOINT = "checkpoint.pt"
CURVE = "curve.jsonl"
FORMAT = 1
"""Checkpoint format version; a checkpoint of another version is refused."""
EVAL_STREAM = 1_000_003
"""Seed stream of the evaluation episodes (training episodes use stream 0)."""


@dataclass(frozen=True)
class TrainConfig:
    """How the reacher is trained: the ``[training]`` table of ``policy.toml``."""

    seed: int = 0
    """Root of every seed: learner init and samples, episodes, random actions, batches."""
    total_steps: int = 400_000
    """Env steps of training (OGBench trains its ant expert for 400k, ``commands.sh``)."""
    random_steps: int = 10_000
    """Initial steps of uniform random actions, before any update (OGBench ``seed_steps``)."""
    batch_size: int = 256
    """Transitions per update (SAC Table 1)."""
    buffer_size: int = 1_000_000
    """Replay buffer capacity (SAC Table 1); the oldest rows are overwritten past it."""
    checkpoint_every: int = 10_000
    """Steps between checkpoints (taken at the next episode end)."""
    eval_every: int = 20_000
    """Steps between evaluations (at the next episode end; one curve line each)."""
    eval_episodes: int = 10
    """Deterministic evaluation episodes per evaluation, fixed seeds."""
    threads: int = 1
    """torch intra-op threads (1: fastest on the 2-core machine, which runs other jobs too;
    results are bitwise reproducible for a fixed count only)."""
    alive_bonus: float = 0.0
    """Added to the learner's reward on every step that does not end in a fall (Ant-v5's
    ``healthy_reward`` is 1.0). 0 in v1 (OGBench's directional reward alone), whose reacher fell
    in 8 of its 10 final evaluation episodes and left 41% of antmaze/medium-v1's rows upside down
    (docs/diagnostics/antmaze.md). Returns in the curve stay the velocity alone."""
    task: GoalTask = field(default_factory=GoalTask)
    """The goal stream (`benchmark.envs.antmaze.ant.GoalTask`)."""
    sac: sac.Config = field(default_factory=sac.Config)
    """The learner's hyperparameters (`baselines.learners.sac.Config`)."""


@dataclass(frozen=True)
class Spec:
    """A policy artifact's ``policy.toml``: its id, description and training config."""

    id: str
    description: str
    training: TrainConfig
    path: Path

    @property
    def hash(self) -> str:
        """sha256 of the spec file's bytes (recorded in the manifest, like a dataset's)."""
        import hashlib

        return hashlib.sha256(self.path.read_bytes()).hexdigest()


def read_spec(path: Path) -> Spec:
    """Read and check ``policy.toml`` (unknown keys and wrong types are errors)."""
    raw = tomllib.loads(path.read_text())
    unknown = sorted(set(raw) - {"id", "description", "training"})
    if unknown or "id" not in raw:
        raise configs.ConfigFileError(f"{path}: needs `id`, may have `description` and "
                                      f"[training]; unknown: {unknown}")
    training = configs.build(TrainConfig, (raw.get("training", {}), f"{path} [training]"))
    return Spec(raw["id"], raw.get("description", ""), training, path)


# ---------------------------------------------------------------------------------- files


def write_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """An uncompressed ``.npz`` whose bytes depend on the arrays only (fixed zip dates), atomic."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        for name in sorted(arrays):
            body = io.BytesIO()
            np.lib.format.write_array(body, np.ascontiguousarray(arrays[name]),
                                      allow_pickle=False)
            z.writestr(zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0)),
                       body.getvalue())
    write_atomic(path, buf.getvalue())


class ReplayBuffer:
    """Transitions (s, a, r, s', terminated) in preallocated arrays, a ring of `capacity` rows.

    ``rows`` counts every row ever added; row i sits at ``i % capacity``.
    """

    FIELDS = {"observations": (OBS_DIM,), "actions": (ACT_DIM,), "rewards": (),
              "next_observations": (OBS_DIM,), "terminated": ()}

    def __init__(self, capacity: int):
        self.capacity = capacity
        self.data = {k: np.zeros((capacity, *shape), np.float32)
                     for k, shape in self.FIELDS.items()}
        self.rows = 0

    def __len__(self) -> int:
        return min(self.rows, self.capacity)

    def add(self, **row: Any) -> None:
        """Append one transition (keyword per field)."""
        i = self.rows % self.capacity
        for k, v in row.items():
            self.data[k][i] = v
        self.rows += 1

    def sample(self, rng: np.random.Generator, size: int) -> dict[str, np.ndarray]:
        """A uniform batch of `size` stored rows."""
        idx = rng.integers(0, len(self), size)
        return {k: v[idx] for k, v in self.data.items()}

    def write_chunk(self, folder: Path, start: int) -> None:
        """Rows ``[start, rows)`` as ``<start>-<end>.npz`` (they must still be stored)."""
        if self.rows == start:
            return
        if self.rows - start > self.capacity:
            raise ValueError("rows to save were already overwritten")
        idx = np.arange(start, self.rows) % self.capacity
        write_npz(folder / f"{start:09d}-{self.rows:09d}.npz",
                  {k: v[idx] for k, v in self.data.items()})

    def load(self, folder: Path, rows: int) -> None:
        """Re-add rows ``[0, rows)`` from the chunks; chunks at or past `rows` are deleted."""
        chunks = sorted(folder.glob("*.npz")) if folder.is_dir() else []
        for path in chunks:
            start, end = (int(x) for x in path.stem.split("-"))
            if start >= rows:  # written by a run killed before its checkpoint
                path.unlink()
                continue
            if start != self.rows or end > rows:
                raise ValueError(f"{path}: chunk does not continue the buffer at row {self.rows}")
            idx = np.arange(start, end) % self.capacity
            with np.load(path) as z:
                for k in self.FIELDS:
                    self.data[k][idx] = z[k]
            self.rows = end
        if self.rows != rows:
            raise ValueError(f"{folder}: chunks hold {self.rows} rows, checkpoint {rows}")


# ---------------------------------------------------------------------------------- training


def episode_seed(seed: int, stream: int, index: int) -> int:
    """The reset seed of episode `index` of a seed stream."""
    return int(np.random.SeedSequence([seed, stream, index]).generate_state(1)[0])


def evaluate(learner: sac.SAC, cfg: TrainConfig, env: AntGoalEnv) -> dict[str, float]:
    """Deterministic episodes with fixed seeds: success = reached / goals that ended.

    A goal ends reached, missed (``goal_steps`` passed) or lost (the ant fell); a goal still open
    at the time limit does not count.
    """
    returns, reached, missed, falls = [], 0, 0, 0
    for i in range(cfg.eval_episodes):
        obs, _ = env.reset(seed=episode_seed(cfg.seed, EVAL_STREAM, i))
        total, done, info = 0.0, False, {}
        while not done:
            obs, reward, terminated, truncated, info = env.step(learner.act(obs))
            total += reward
            done = terminated or truncated
        returns.append(total)
        reached += info["goals_reached"]
        missed += info["goals_missed"]
        falls += int(terminated)
    ended = reached + missed + falls
    return {"success": reached / ended if ended else 0.0, "return": float(np.mean(returns)),
            "goals_reached": reached / cfg.eval_episodes, "goals_missed": missed,
            "falls": falls}


class Trainer:
    """One training run of a spec in a run folder: resume, train, checkpoint, publish."""

    def __init__(self, spec: Spec, run_dir: Path, log: Any = print):
        self.spec, self.cfg, self.run_dir, self.log = spec, spec.training, Path(run_dir), log
        cfg = self.cfg
        self.learner = sac.SAC(OBS_DIM, ACT_DIM, cfg.sac, seed=cfg.seed)
        self.buffer = ReplayBuffer(cfg.buffer_size)
        self.rng = np.random.default_rng([cfg.seed, 1])  # random actions and batches
        self.step = self.episode = self.saved_rows = self.curve_lines = 0
        self.wall_s = 0.0
        self.next_eval, self.next_checkpoint = cfg.eval_every, cfg.checkpoint_every
        self.stats = _EpisodeStats()
        self.last_update: dict[str, float] = {}
        self._resume()

    # ------------------------------------------------------------------------------ state

    @property
    def config_dict(self) -> dict[str, Any]:
        """The config as the checkpoint records it."""
        return configs.to_dict(self.cfg)

    def _resume(self) -> None:
        path = self.run_dir / CHECKPOINT
        if not path.is_file():
            return
        state = torch.load(path, weights_only=True)
        if state["format"] != FORMAT:
            raise ValueError(f"{path}: checkpoint format {state['format']}, expected {FORMAT}")
        if state["config"] != self.config_dict or state["id"] != self.spec.id:
            raise ValueError(f"{path} was trained with another config or id; the spec changed "
                             "(bump the artifact's version) or use another --run-dir")
        self.learner.load_state_dict(state["learner"])
        self.rng.bit_generator.state = state["rng"]
        for key in ("step", "episode", "wall_s", "next_eval", "next_checkpoint", "curve_lines",
                    "last_update"):
            setattr(self, key, state[key])
        self.stats = _EpisodeStats(**state["stats"])
        self.buffer.load(self.run_dir / "buffer", state["rows"])
        self.saved_rows = state["rows"]
        curve = self.run_dir / CURVE
        lines = curve.read_text().splitlines(keepends=True) if curve.is_file() else []
        if len(lines) != self.curve_lines:  # evaluations after the checkpoint: redone
            write_atomic(curve, "".join(lines[: self.curve_lines]))
        self.log(f"resumed {self.spec.id} at step {self.step} (episode {self.episode}, "
                 f"{self.wall_s / 60:.1f} min so far)")

    def checkpoint(self, started: float) -> None:
        """Buffer chunk, then the checkpoint, each atomically."""
        self.buffer.write_chunk(self.run_dir / "buffer", self.saved_rows)
        state = {
            "format": FORMAT, "id": self.spec.id, "config": self.config_dict,
            "learner": self.learner.state_dict(), "rng": self.rng.bit_generator.state,
            "step": self.step, "episode": self.episode, "rows": self.buffer.rows,
            "wall_s": self.wall_s + time.perf_counter() - started,
            "next_eval": self.next_eval, "next_checkpoint": self.next_checkpoint,
            "curve_lines": self.curve_lines, "stats": dataclasses.asdict(self.stats),
            "last_update": self.last_update,
        }
        body = io.BytesIO()
        torch.save(state, body)
        write_atomic(self.run_dir / CHECKPOINT, body.getvalue())
        self.saved_rows = self.buffer.rows

    # ------------------------------------------------------------------------------ loop

    def train(self, stop_at: int | None = None) -> bool:
        """Train to ``total_steps`` (or the first checkpoint at or after `stop_at`).

        Returns:
            Whether training is complete.
        """
        cfg = self.cfg
        threads = torch.get_num_threads()
        torch.set_num_threads(cfg.threads)
        try:
            return self._train(stop_at)
        finally:
            torch.set_num_threads(threads)

    def _train(self, stop_at: int | None) -> bool:
        cfg = self.cfg
        self.run_dir.mkdir(parents=True, exist_ok=True)
        env, eval_env = AntGoalEnv(cfg.task), AntGoalEnv(cfg.task)
        started = time.perf_counter()
        segment_step, segment_t = self.step, started
        clock: list[tuple[int, float]] = []  # (step, time) of this session's first update
        while self.step < cfg.total_steps:
            self._episode(env, clock)
            if self.step >= self.next_eval or self.step >= cfg.total_steps:
                self.next_eval = (self.step // cfg.eval_every + 1) * cfg.eval_every
                rate = (self.step - segment_step) / max(time.perf_counter() - segment_t, 1e-9)
                self._record(evaluate(self.learner, cfg, eval_env), started, rate)
                segment_step, segment_t = self.step, time.perf_counter()
            if self.step >= self.next_checkpoint or self.step >= cfg.total_steps:
                self.next_checkpoint = (self.step // cfg.checkpoint_every + 1) \
                    * cfg.checkpoint_every
                self.checkpoint(started)
                self.log(f"checkpoint at step {self.step}/{cfg.total_steps}" + self._eta(clock))
                if stop_at is not None and self.step >= stop_at:
                    break
        env.close()
        eval_env.close()
        self.wall_s += time.perf_counter() - started
        return self.step >= cfg.total_steps

    def _eta(self, clock: list[tuple[int, float]]) -> str:
        """Steps/s with updates this session and the time left at that rate."""
        if not clock or self.step <= clock[0][0]:
            return ""
        rate = (self.step - clock[0][0]) / max(time.perf_counter() - clock[0][1], 1e-9)
        left = (self.cfg.total_steps - self.step) / rate / 60
        return f" ({rate:.0f} steps/s with updates, ~{left:.0f} min left)"

    def _episode(self, env: AntGoalEnv, clock: list[tuple[int, float]]) -> None:
        """One training episode (it ends early at ``total_steps``)."""
        cfg = self.cfg
        obs, _ = env.reset(seed=episode_seed(cfg.seed, 0, self.episode))
        total, length, info, terminated = 0.0, 0, {}, False
        while True:
            if self.step < cfg.random_steps:
                action = self.rng.uniform(-1.0, 1.0, ACT_DIM).astype(np.float32)
            else:
                action = self.learner.act(obs, deterministic=False)
            next_obs, reward, terminated, truncated, info = env.step(action)
            learned = reward + (0.0 if terminated else cfg.alive_bonus)
            self.buffer.add(observations=obs, actions=action, rewards=learned,
                            next_observations=next_obs, terminated=float(terminated))
            self.step += 1
            if self.step >= cfg.random_steps:
                if not clock:
                    clock.append((self.step, time.perf_counter()))
                self.last_update = self.learner.update(
                    self.buffer.sample(self.rng, cfg.batch_size))
            total += reward
            length += 1
            obs = next_obs
            if terminated or truncated or self.step >= cfg.total_steps:
                break
        self.episode += 1
        self.stats.add(total, length, info["goals_reached"], info["goals_missed"], terminated)

    def _record(self, result: dict[str, float], started: float, rate: float) -> None:
        wall = self.wall_s + time.perf_counter() - started
        # steps_per_s: env steps since the previous evaluation per second, evaluation excluded.
        record = {"step": self.step, "episodes": self.episode, "wall_s": round(wall, 1),
                  "steps_per_s": round(rate, 1), "eval": result,
                  "train": self.stats.summary(), "sac": self.last_update}
        self.stats = _EpisodeStats()
        with (self.run_dir / CURVE).open("a") as f:
            f.write(json.dumps(record) + "\n")
            f.flush()
        self.curve_lines += 1
        self.log(f"step {self.step}/{self.cfg.total_steps} | eval success "
                 f"{result['success']:.2f}, return {result['return']:.1f}, goals/episode "
                 f"{result['goals_reached']:.1f}, falls {result['falls']} | train return "
                 f"{record['train']['return']:.1f} | {wall / 60:.1f} min of training")

    # ------------------------------------------------------------------------------ publish

    def publish(self, out: Path) -> dict[str, Any]:
        """Write the trained policy, its manifest and curve into the artifact folder `out`."""
        out = Path(out)
        actor = {k: v.detach().cpu().numpy() for k, v in self.learner.actor.state_dict().items()}
        write_npz(out / POLICY_FILE, actor)
        curve_text = (self.run_dir / CURVE).read_text()
        write_atomic(out / CURVE, curve_text)
        records = [json.loads(x) for x in curve_text.splitlines() if x.strip()]
        c = self.cfg.sac
        manifest = {
            "manifest_version": 1, "id": self.spec.id, "kind": "policy",
            "spec_hash": self.spec.hash,
            "files": [{"path": POLICY_FILE, "sha256": sha256_file(out / POLICY_FILE),
                       "bytes": (out / POLICY_FILE).stat().st_size}],
            "network": {"obs_dim": OBS_DIM, "act_dim": ACT_DIM,
                        "hidden_dims": list(c.hidden_dims), "activation": "relu",
                        "output": "tanh(mean); mean, log std = last layer's halves",
                        "log_std_min": c.log_std_min, "log_std_max": c.log_std_max},
            "training": {"steps": self.step, "episodes": self.episode,
                         "wall_s": round(self.wall_s, 1), "threads": self.cfg.threads,
                         "final_eval": records[-1]["eval"] if records else None},
            "code_version": provenance.code_version(),
            "packages": provenance.package_versions(),
            "hardware": provenance.hardware(),
        }
        write_atomic(out / MANIFEST_FILE, json.dumps(manifest, indent=2) + "\n")
        plot_curve(records, out / "curve.png", self.spec.id)
        return manifest


@dataclass
class _EpisodeStats:
    """Training episodes since the last curve line."""

    episodes: int = 0
    return_sum: float = 0.0
    length_sum: int = 0
    reached: int = 0
    missed: int = 0
    falls: int = 0

    def add(self, ret: float, length: int, reached: int, missed: int, fell: bool) -> None:
        self.episodes += 1
        self.return_sum += ret
        self.length_sum += length
        self.reached += reached
        self.missed += missed
        self.falls += int(fell)

    def summary(self) -> dict[str, float]:
        n = max(self.episodes, 1)
        ended = self.reached + self.missed + self.falls
        return {"episodes": self.episodes, "return": self.return_sum / n,
                "length": self.length_sum / n, "success": self.reached / ended if ended else 0.0,
                "falls": self.falls}


def plot_curve(records: list[dict[str, Any]], path: Path, title: str) -> None:
    """Evaluation success and returns against env steps, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [r["step"] for r in records]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.5))
    a.plot(steps, [r["eval"]["success"] for r in records], marker="o")
    a.set(xlabel="env steps", ylabel="goals reached / goals ended", ylim=(0, 1.02),
          title="evaluation success (deterministic)")
    b.plot(steps, [r["eval"]["return"] for r in records], marker="o", label="evaluation")
    b.plot(steps, [r["train"]["return"] for r in records], marker=".", label="training")
    b.set(xlabel="env steps", ylabel="episode return (m/s summed)", title="return")
    b.legend()
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    write_atomic(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    """The command line (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("artifact", nargs="?", default=REACHER_ID,
                        help=f"policy artifact id under datasets/ (default {REACHER_ID})")
    parser.add_argument("--spec", type=Path, help="training spec (default: the artifact's "
                        f"{SPEC_FILE})")
    parser.add_argument("--run-dir", type=Path, help="checkpoints, buffer and curve (default: "
                        "$REWARDLESS_RUNS or runs/checkpoints, then the artifact id)")
    parser.add_argument("--out", type=Path, help="where the finished policy is published "
                        "(default: the artifact folder under datasets/)")
    parser.add_argument("--stop-at", type=int, help="pause at the first checkpoint at or after "
                        "this step (rerun to continue)")
    args = parser.parse_args(argv)
    folder = paths.datasets_root() / args.artifact
    spec = read_spec(args.spec or folder / SPEC_FILE)
    if spec.id != args.artifact and args.spec is None:
        raise SystemExit(f"{spec.path}: id {spec.id!r} is not its folder's {args.artifact!r}")
    run_dir = args.run_dir or paths.runs_root() / spec.id
    cfg = spec.training
    print(f"{spec.id}: {cfg.total_steps} steps, SAC {list(cfg.sac.hidden_dims)}, batch "
          f"{cfg.batch_size}, {cfg.threads} thread(s); run folder {run_dir}", flush=True)
    trainer = Trainer(spec, run_dir, log=lambda m: print(m, flush=True))
    if not trainer.train(stop_at=args.stop_at):
        print(f"paused at step {trainer.step} of {cfg.total_steps}; rerun to continue")
        return 0
    out = args.out or folder
    manifest = trainer.publish(out)
    print(f"published {out / POLICY_FILE} (sha256 {manifest['files'][0]['sha256'][:16]}...), "
          f"final evaluation {manifest['training']['final_eval']}, "
          f"{manifest['training']['wall_s'] / 3600:.2f} h")
    return 0


if __name__ == "__main__":
    sys.exit(main())
