"""`load()`: one call from a dataset id to the arrays a view allows."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from benchmark.data import views as V
from benchmark.data.cache import dataset_dir
from benchmark.data.manifest import MANIFEST_NAME, check_files, read_manifest
from benchmark.data.reader import Shard, decode_png, read_shard
from benchmark.data.spec import get_spec
from benchmark.errors import DatasetError


def load(
    dataset_id: str,
    view: str | V.View = "unlabeled",
    *,
    root: Path | None = None,
    images: bool | None = None,
    verify: bool = True,
) -> V.Transitions | V.SuccessExamples:
    """Load `dataset_id` from the cache through `view`.

    Args:
        dataset_id: ``namespace/name-vN``.
        view: A view from `benchmark.data.views` or its string form (``"labeled:door-open"``).
        root: Cache root holding the dataset (default `cache_root()`).
        images: Decode image frames (default: when the dataset has them). State-based
            profiles pass False and skip the PNG decode entirely.
        verify: Check every file's sha256 against the manifest first.

    Raises:
        DatasetError: unknown id, dataset not in the cache, checksum mismatch, damaged file,
            or a view the dataset cannot serve.
    """
    spec = get_spec(dataset_id)
    view = V.parse(view)
    folder = dataset_dir(dataset_id, root)
    manifest_path = folder / MANIFEST_NAME
    if not manifest_path.is_file():
        raise DatasetError(
            f"dataset {dataset_id} is not in {folder} (no {MANIFEST_NAME}); run "
            f"`rewardless datasets get {dataset_id}` first"
        )
    manifest = read_manifest(manifest_path)
    if verify:
        problems = check_files(manifest, folder)
        if problems:
            raise DatasetError(f"dataset {dataset_id} failed verification: " + "; ".join(problems))
    want_images = spec.images if images is None else (images and spec.images)
    need_oracle = not isinstance(view, V.Unlabeled)
    if spec.kind == "success_examples" and not isinstance(view, V.SuccessExamplesView):
        raise DatasetError(
            f"{dataset_id} holds success examples; load it with success_examples(task)"
        )
    if isinstance(view, (V.Labeled, V.SuccessExamplesView)) and view.task is not None:
        if view.task not in spec.tasks:
            raise DatasetError(f"{dataset_id}: unknown task {view.task!r}; tasks: {spec.tasks}")

    paths = [folder / f.path for f in manifest.files]
    with ThreadPoolExecutor(max_workers=min(8, os.cpu_count() or 1)) as pool:
        shards = list(
            pool.map(lambda p: read_shard(p, oracle=need_oracle, images=want_images,
                                          dataset_id=dataset_id), paths)
        )
    return _assemble(dataset_id, spec.tasks, spec.kind, shards, view, want_images)


def _assemble(dataset_id, tasks, kind, shards: list[Shard], view, want_images):
    episodes = [ep for s in shards for ep in s.episodes]
    if not episodes:
        raise DatasetError(f"dataset {dataset_id} has no episodes")
    lengths = np.fromiter((len(ep.actions) for ep in episodes), np.int64, len(episodes))
    starts = np.concatenate([[0], np.cumsum(lengths + 1)[:-1]])
    episode_ids = np.repeat(np.arange(len(episodes)), lengths)
    row = np.arange(int(lengths.sum())) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    obs_index = starts[episode_ids] + row
    frames = _decode_frames(shards) if want_images else None
    task_of_episode = np.fromiter((ep.task_id for ep in episodes), np.int64, len(episodes))

    if kind == "success_examples":
        # Each stored episode is one success state: zero transitions, one observation.
        assert isinstance(view, V.SuccessExamplesView)
        keep = task_of_episode == tasks.index(view.task)
        return V.SuccessExamples(
            dataset_id,
            view.task,
            np.stack([ep.observations[0] for ep, k in zip(episodes, keep, strict=True) if k]),
            None if frames is None else np.ascontiguousarray(frames[starts[keep]]),
        )

    task_ids = task_of_episode[episode_ids]
    observations, next_observations = _observation_columns(episodes, int(lengths.sum()))
    rewards = reward_mask = None
    if not isinstance(view, V.Unlabeled):
        oracle = np.concatenate([r for s in shards for r in s.oracle_rewards])  # (N, K)
        if isinstance(view, V.Oracle):
            rewards, reward_mask = np.ascontiguousarray(oracle), np.ones(len(task_ids), bool)
        elif isinstance(view, V.Labeled) and view.task is None:
            rewards = np.ascontiguousarray(oracle[np.arange(len(task_ids)), task_ids])
            reward_mask = np.ones(len(task_ids), bool)
        else:
            t = tasks.index(view.task)
            reward_mask = task_ids == t
            own = np.where(reward_mask, oracle[:, t], np.nan).astype(np.float32)
            if isinstance(view, V.SuccessExamplesView):
                # A success example is the state reached by a reward-1 transition of the
                # task's own (labeled) data: the data-sharing paper's adaptation of VICE/RCE.
                hit = reward_mask & (own >= 1.0)
                return V.SuccessExamples(
                    dataset_id,
                    view.task,
                    np.ascontiguousarray(next_observations[hit]),
                    None if frames is None else np.ascontiguousarray(frames[obs_index[hit] + 1]),
                )
            rewards = own
    return V.Transitions(
        dataset_id=dataset_id,
        view=str(view),
        tasks=tuple(tasks),
        observations=observations,
        actions=np.concatenate([ep.actions for ep in episodes]),
        next_observations=next_observations,
        terminated=np.concatenate([ep.terminated for ep in episodes]),
        truncated=np.concatenate([ep.truncated for ep in episodes]),
        task_ids=task_ids,
        episode_ids=episode_ids,
        rewards=rewards,
        reward_mask=reward_mask,
        images=frames,
        image_index=obs_index if frames is not None else None,
        next_image_index=obs_index + 1 if frames is not None else None,
    )


def _observation_columns(episodes, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Observation and next-observation rows, filled by slices (no gather, one copy each)."""
    dim = episodes[0].observations.shape[1:]
    dtype = episodes[0].observations.dtype
    obs = np.empty((n, *dim), dtype)
    nxt = np.empty((n, *dim), dtype)
    i = 0
    for ep in episodes:
        t = len(ep.actions)
        obs[i : i + t] = ep.observations[:-1]
        nxt[i : i + t] = ep.observations[1:]
        i += t
    return obs, nxt


def _decode_frames(shards: list[Shard]) -> np.ndarray | None:
    payloads = [f for s in shards for f in (s.frames or [])]
    if not payloads:
        return None
    first = decode_png(payloads[0])
    out = np.empty((len(payloads), *first.shape), np.uint8)

    def work(i: int) -> None:
        out[i] = decode_png(payloads[i])

    # OpenCV releases the GIL while decoding, so threads decode in parallel.
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        list(pool.map(work, range(len(payloads)), chunksize=256))
    return out
