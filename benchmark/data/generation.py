"""Generate a dataset from its spec: deterministic, parallel over shards, atomic and resumable.

Every episode's seed is derived from the spec's root seed and the episode's position
(``numpy.random.SeedSequence(seed, spawn_key=(group, episode))``), so a shard's bytes do not
depend on which worker made it or in what order. Transitions datasets use even reset seeds and
success-example sets odd ones, so success examples never come from an episode of an offline
dataset. Each shard is written atomically; a rerun skips shards already complete for the same
spec and code version. The manifest is written last: a dataset is complete exactly when its
manifest exists.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmark.data import format as fmt
from benchmark.data.cache import dataset_dir
from benchmark.data.download import sha256_file
from benchmark.data.episode import Behaviour, Episode
from benchmark.data.manifest import (
    MANIFEST_NAME,
    MANIFEST_VERSION,
    FileEntry,
    Fingerprint,
    Manifest,
    TaskStats,
    write_manifest,
)
from benchmark.data.reader import check_identity, check_integrity, read_metadata, read_shard
from benchmark.data.spec import DatasetSpec, get_spec
from benchmark.data.writer import write_shard
from benchmark.errors import DatasetError
from benchmark.processes import worker_pool
from benchmark.provenance import code_version, generator_version, hardware, package_versions

#: Attempts per wanted success example before a shard gives up (expert success is >= 90%).
MAX_ATTEMPTS_PER_EXAMPLE = 20


@dataclass(frozen=True)
class ShardPlan:
    """One shard: a slice of one group's episodes (or success examples)."""

    group: int
    index: int
    start: int
    stop: int

    @property
    def name(self) -> str:
        """File name of the shard."""
        return f"shard-g{self.group:02d}-{self.index:04d}.mcap"


def plan_shards(spec: DatasetSpec) -> list[ShardPlan]:
    """Split every group into shards of `spec.episodes_per_shard` episodes or examples."""
    plans = []
    per = spec.episodes_per_shard
    for g, group in enumerate(spec.groups):
        n = group.examples if spec.kind == "success_examples" else group.episodes
        assert n is not None
        for i, start in enumerate(range(0, n, per)):
            plans.append(ShardPlan(g, i, start, min(start + per, n)))
    return plans


def episode_seed(spec: DatasetSpec, group: int, position: int, attempt: int = 0) -> int:
    """The reset seed of an episode: even for transitions data, odd for success examples."""
    key = (group, position) if spec.kind == "transitions" else (group, position, attempt)
    state = np.random.SeedSequence(spec.seed, spawn_key=key).generate_state(1)[0]
    half = int(state) >> 1
    return 2 * half + (1 if spec.kind == "success_examples" else 0)


def assign_behaviours(spec: DatasetSpec, group: int) -> list[Behaviour]:
    """Behaviour of each episode of `group`: exact shares of the weights, in seeded order."""
    g = spec.groups[group]
    n = g.examples if spec.kind == "success_examples" else g.episodes
    assert n is not None
    weights = np.array([b.weight for b in g.behaviours], float)
    quota = weights / weights.sum() * n
    counts = np.floor(quota).astype(int)
    for i in np.argsort(-(quota - counts), kind="stable")[: n - counts.sum()]:
        counts[i] += 1
    order = np.repeat(np.arange(len(counts)), counts)
    np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(group,))).shuffle(order)
    behaviours = [b.to_behaviour() for b in g.behaviours]
    return [behaviours[i] for i in order]


_ROLLERS: dict[tuple[str, bool], object] = {}


def _roller(domain: str, images: bool):
    from benchmark.envs import make_roller

    key = (domain, images)
    if key not in _ROLLERS:
        _ROLLERS[key] = make_roller(domain, images=images)
    return _ROLLERS[key]


def shard_episodes(spec: DatasetSpec, plan: ShardPlan) -> Iterator[Episode]:
    """Roll out the episodes of one shard (for success examples: one-state episodes)."""
    roller = _roller(spec.domain, spec.images)
    group = spec.groups[plan.group]
    task_id = spec.tasks.index(group.task)
    behaviours = assign_behaviours(spec, plan.group)
    for pos in range(plan.start, plan.stop):
        if spec.kind == "transitions":
            yield roller.rollout(group.task, behaviours[pos], episode_seed(spec, plan.group, pos))
            continue
        for attempt in range(MAX_ATTEMPTS_PER_EXAMPLE):
            seed = episode_seed(spec, plan.group, pos, attempt)
            ep = roller.rollout(group.task, behaviours[pos], seed)
            hits = np.flatnonzero(ep.successes[:, task_id])
            if len(hits):
                t = int(hits[0]) + 1  # observation right after the first successful step
                yield Episode(
                    task_id,
                    seed,
                    ep.policy,
                    ep.observations[t : t + 1],
                    ep.actions[:0],
                    ep.terminated[:0],
                    ep.truncated[:0],
                    ep.rewards[:0],
                    ep.successes[:0],
                    None if ep.images is None else ep.images[t : t + 1],
                )
                break
        else:
            raise DatasetError(
                f"{spec.id}: no success for {group.task} in {MAX_ATTEMPTS_PER_EXAMPLE} "
                f"attempts at example {pos}; the behaviour cannot produce success examples"
            )


def _shard_is_current(path: Path, spec: DatasetSpec) -> bool:
    """Whether an existing shard can be kept: made from this spec by this generator, and whole.

    The whole file is read once (chunk and data-section CRCs) and its metadata must name this
    dataset and shard, so a damaged shard is regenerated, never kept and blessed into a new
    manifest.
    """
    if not path.is_file():
        return False
    try:
        meta = check_identity(path, read_metadata(path), spec.id)
        if (meta.get("spec_hash"), meta.get("generator")) != (
                spec.hash, generator_version(spec.domain)):
            return False
        check_integrity(path)
    except DatasetError:
        return False
    return True


def _make_shard(dataset_id: str, plan: ShardPlan, folder: str) -> str:
    spec = get_spec(dataset_id)
    path = Path(folder) / plan.name
    write_shard(
        path,
        shard_episodes(spec, plan),
        dataset_id=spec.id,
        tasks=spec.tasks,
        spec_hash=spec.hash,
        shard=plan.name,
        generator=generator_version(spec.domain),
        images=spec.images,
    )
    return plan.name


def generate(
    dataset_id: str,
    *,
    out: Path | None = None,
    workers: int = 1,
    on_shard: Callable[[str, int, int], None] | None = None,
    locked: bool = False,
) -> Manifest:
    """Generate `dataset_id` into the cache (or `out`) and return its manifest.

    Args:
        dataset_id: The dataset to generate.
        out: Root folder to write under instead of the cache root.
        workers: Worker processes; 1 generates in this process.
        on_shard: Called as ``on_shard(name, done, total)`` after each shard completes (or is
            found complete), for progress display.
        locked: The caller already holds `exclusive` on the dataset's folder; otherwise it is
            taken here, and another process holding it is an error (`DatasetError`).
    """
    spec = get_spec(dataset_id)
    folder = dataset_dir(dataset_id, out, create=True)
    if locked:
        return _generate_locked(spec, folder, workers, on_shard)
    with exclusive(folder):
        return _generate_locked(spec, folder, workers, on_shard)


@contextlib.contextmanager
def exclusive(folder: Path, wait: bool = False,
              on_wait: Callable[[str], None] = lambda _: None) -> Iterator[None]:
    """Hold an exclusive lock on `folder` so two processes never write the same dataset.

    Another holder is an error (`DatasetError`, naming its pid) unless `wait`: then
    ``on_wait(pid)`` is called once and the lock is taken when the holder lets it go (its
    process ends or it finishes: a killed holder's lock goes with it).
    """
    lock_path = folder / ".generate.lock"
    with open(lock_path, "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            lock.seek(0)
            holder = lock.read().strip() or "?"
            if not wait:
                raise DatasetError(
                    f"{folder}: another generation (pid {holder}) is writing this dataset; wait "
                    "for it to finish or stop it (a rerun resumes where it stopped)"
                ) from exc
            on_wait(holder)
            fcntl.flock(lock, fcntl.LOCK_EX)
        lock.truncate(0)
        lock.write(str(os.getpid()))
        lock.flush()
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _generate_locked(
    spec: DatasetSpec, folder: Path, workers: int, on_shard: Callable[[str, int, int], None] | None
) -> Manifest:
    (folder / MANIFEST_NAME).unlink(missing_ok=True)  # incomplete until rewritten at the end
    plans = plan_shards(spec)
    todo = [p for p in plans if not _shard_is_current(folder / p.name, spec)]
    done = len(plans) - len(todo)
    if on_shard and done:
        on_shard("(resumed)", done, len(plans))
    t0 = time.perf_counter()
    if workers <= 1:
        for plan in todo:
            _make_shard(spec.id, plan, str(folder))
            done += 1
            if on_shard:
                on_shard(plan.name, done, len(plans))
    else:
        with worker_pool(workers) as pool:  # stops its workers on Ctrl-C / SIGTERM / error
            pending = {pool.submit(_make_shard, spec.id, p, str(folder)) for p in todo}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    name = fut.result()
                    done += 1
                    if on_shard:
                        on_shard(name, done, len(plans))
    elapsed = time.perf_counter() - t0
    manifest = build_manifest(spec, folder, [p.name for p in plans], elapsed)
    write_manifest(manifest, folder / MANIFEST_NAME)
    return manifest


def build_manifest(
    spec: DatasetSpec, folder: Path, names: list[str], seconds: float | None
) -> Manifest:
    """Hash the shard files and compute the fingerprint of their content."""
    files = [
        FileEntry(path=n, sha256=sha256_file(folder / n), bytes=(folder / n).stat().st_size)
        for n in names
    ]
    shards = [read_shard(folder / n, oracle=True) for n in names]
    return Manifest(
        manifest_version=MANIFEST_VERSION,
        id=spec.id,
        schema_version=fmt.SCHEMA_VERSION,
        spec_hash=spec.hash,
        code_version=code_version(),
        packages=package_versions(),
        generation_seconds=None if seconds is None else round(seconds, 1),
        hardware=dict(hardware()),
        files=files,
        fingerprint=fingerprint(spec, shards),
    )


def fingerprint(spec: DatasetSpec, shards) -> Fingerprint:
    """Counts, per-task success rates and means of the data in `shards`."""
    per_task = {}
    obs_sum = act_sum = None
    n_obs = n_act = 0
    episodes = transitions = 0
    stats: dict[int, list] = {}
    for shard in shards:
        for ep, rew, suc in zip(
            shard.episodes, shard.oracle_rewards, shard.oracle_successes, strict=True
        ):
            t = ep.task_id
            s = stats.setdefault(t, [0, 0, 0, 0.0])
            s[0] += 1
            s[1] += len(ep.actions)
            # success examples are themselves successes; transitions: ever succeeded in own task
            s[2] += 1 if len(ep.actions) == 0 else int(suc[:, t].any())
            s[3] += float(rew[:, t].sum()) if len(rew) else 0.0
            obs = ep.observations.astype(np.float64)
            obs_sum = obs.sum(0) if obs_sum is None else obs_sum + obs.sum(0)
            n_obs += len(obs)
            if len(ep.actions):
                act = ep.actions.astype(np.float64).sum(0)
                act_sum = act if act_sum is None else act_sum + act
                n_act += len(ep.actions)
            episodes += 1
            transitions += len(ep.actions)
    for t, (n_ep, n_tr, n_succ, r_sum) in sorted(stats.items()):
        per_task[spec.tasks[t]] = TaskStats(
            episodes=n_ep,
            transitions=n_tr,
            success_rate=round(n_succ / n_ep, 4),
            reward_mean=round(r_sum / n_tr, 4) if n_tr else 1.0,
        )
    return Fingerprint(
        episodes=episodes,
        transitions=transitions,
        per_task=per_task,
        observation_mean=[round(float(x), 5) for x in (obs_sum / max(n_obs, 1))],
        action_mean=[] if act_sum is None else [round(float(x), 5) for x in act_sum / n_act],
    )
