"""Datasets for other libraries: a D4RL-style ``.npz`` or a Minari dataset, from one view.

Both are written from what `benchmark.data.load` returns for the view, never from the MCAP files
directly, so an export holds exactly what a method declaring that view is handed: no second data
path to drift from the real one.

Names. An export is of one dataset version through one view, and its name says both. Our
``<ns>/<name>-vN`` through view V becomes

* Minari id ``rewardless/<ns>/<name>-<V>-vN`` (Minari's ``namespace/dataset-vN``, namespace
  ``rewardless/<ns>``), e.g. ``rewardless/toy/reach-labeled-v1``;
* npz file ``<ns>-<name>-<V>-vN.npz`` with its sidecar ``<ns>-<name>-<V>-vN.json``;

where V is ``unlabeled``, ``labeled``, ``labeled-<task>`` or ``oracle``, followed by ``-images``
for an export with the image frames. Our version N is kept: it is bumped for any change of data,
labels or env, which is what Minari's version means too.

Images. An image export (``images=True``, datasets generated with frames) adds them: npz
``images`` (M, H, W, 3) uint8 with ``image_index`` / ``next_image_index`` (N,) into it (each frame
stored once); Minari observations become the env's own ``Dict(image, state)`` (the registered env
with ``images=True``), the frames repeated per observation as Minari stores them.

Rewards. ``rewards`` is the reward of each row's own task where the view labels the row and NaN
where it does not (every row of ``unlabeled``, other tasks' rows of ``labeled:<task>``; the npz
adds ``reward_mask``): a consumer that ignores the mask gets NaN losses, not silently wrong zeros.
``oracle`` adds every task's reward (npz ``task_rewards`` (N, K); Minari ``infos["task_rewards"]``
(T+1, K), row 0 the reset's and NaN, as Minari's infos are one per observation).

Endings. Terminations and truncations stay separate: npz ``terminals`` / ``timeouts`` (D4RL's
names), Minari ``terminations`` / ``truncations``.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.data import views
from benchmark.errors import DatasetError, ExportError

FORMATS = ("npz", "minari")
#: Version of the sidecar's layout (``rewardless_export`` in the JSON).
SIDECAR_VERSION = 1
#: Minari's namespace above ours.
MINARI_NAMESPACE = "rewardless"
#: The sidecar's name inside an exported Minari dataset's folder.
MINARI_SIDECAR = "rewardless.json"


@dataclass(frozen=True)
class Exported:
    """What `export` wrote.

    Attributes:
        format: ``"npz"`` or ``"minari"``.
        path: The npz file, or the Minari dataset's folder.
        sidecar: The JSON naming dataset, content sha256, view and version.
        name: The export's name: the npz file's stem or the Minari dataset id.
        episodes: Episodes exported.
        transitions: Transitions exported.
    """

    format: str
    path: Path
    sidecar: Path
    name: str
    episodes: int
    transitions: int


def export_name(dataset_id: str, view: str | views.View, images: bool = False) -> str:
    """``<ns>/<name>-<view>[-images]-vN`` for `dataset_id` through `view` (module docstring).

    Raises:
        ValueError: A view that is not a transitions view.
    """
    v = views.parse(view)
    if isinstance(v, views.SuccessExamplesView):
        raise ValueError(f"view {v} holds success examples, not transitions; exports are of "
                         "unlabeled, labeled[:TASK] or oracle")
    slug = str(v).replace(":", "-")
    namespace, _, versioned = dataset_id.partition("/")
    name, version = re.fullmatch(r"(.+)-v(\d+)", versioned).groups()  # ids are validated
    return f"{namespace}/{name}-{slug}{'-images' if images else ''}-v{version}"


def minari_id(dataset_id: str, view: str | views.View, images: bool = False) -> str:
    """The Minari dataset id of an export, ``rewardless/<ns>/<name>-<view>[-images]-vN``."""
    return f"{MINARI_NAMESPACE}/{export_name(dataset_id, view, images)}"


def minari_root(root: Path | None = None) -> Path:
    """Minari's datasets root: `root`, else ``$MINARI_DATASETS_PATH``, else Minari's default."""
    if root is not None:
        return Path(root)
    env = os.environ.get("MINARI_DATASETS_PATH")
    return Path(env) if env else Path.home() / ".minari" / "datasets"


def export(
    dataset_id: str,
    format: str,
    *,
    view: str | views.View = "labeled",
    out: Path | None = None,
    images: bool = False,
    root: Path | None = None,
    force: bool = False,
) -> Exported:
    """Export the cached `dataset_id` through `view` as an npz file or a Minari dataset.

    Args:
        dataset_id: ``namespace/name-vN``, present in the cache (``rewardless datasets get``).
        format: ``"npz"`` or ``"minari"``.
        view: ``unlabeled``, ``labeled``, ``labeled:TASK`` or ``oracle`` (or a `views` object).
        out: npz: the folder to write into (default the working directory). minari: the
            datasets root (default ``$MINARI_DATASETS_PATH``, else Minari's ``~/.minari/datasets``).
        images: Include the image frames (npz only; the dataset must have them).
        root: Data cache root (default ``$REWARDLESS_DATA``).
        force: Replace an existing export of the same name (else it is refused).

    Returns:
        What was written (`Exported`).

    Raises:
        ExportError: Unknown format, an export that exists (without `force`), images asked of a
            dataset without them or of Minari, or an output folder that cannot be written; the
            message names the path. Nothing is left half-written.
        benchmark.errors.DatasetError: Unknown id, dataset not in the cache, damaged files.
        ValueError: Unknown view.
    """
    from benchmark.data import get_spec, load
    from benchmark.data.cache import dataset_dir
    from benchmark.data.manifest import MANIFEST_NAME, read_manifest

    if format not in FORMATS:
        raise ExportError(f"unknown export format {format!r}; use one of {', '.join(FORMATS)}")
    if format == "minari":
        try:
            import minari  # noqa: F401
        except ImportError as exc:
            raise ExportError("the minari format needs the package minari: pip install "
                              "'rewardless[export]'") from exc
    spec = get_spec(dataset_id)
    if spec.kind != "transitions":
        raise ExportError(f"{dataset_id} holds success examples; only transitions datasets are "
                          "exported")
    parsed = views.parse(view)
    name = export_name(dataset_id, parsed, images)
    if isinstance(parsed, views.Labeled) and parsed.task not in (None, *spec.tasks):
        raise DatasetError(f"{dataset_id}: unknown task {parsed.task!r}; tasks: {spec.tasks}")
    if images and not spec.images:
        raise ExportError(f"{dataset_id} has no images; export it without --images")
    # Present and whole before anything is created (load checks the sha256s again).
    manifest_path = dataset_dir(dataset_id, root) / MANIFEST_NAME
    if not manifest_path.is_file():
        raise DatasetError(f"dataset {dataset_id} is not in {manifest_path.parent} (no "
                           f"{MANIFEST_NAME}); run `rewardless datasets get {dataset_id}` first")
    manifest = read_manifest(manifest_path)
    target_dir = (Path(out) if out is not None else Path.cwd()) if format == "npz" else \
        minari_root(out)
    _check_writable(target_dir)
    target = (target_dir / f"{name.replace('/', '-')}.npz" if format == "npz"
              else target_dir / MINARI_NAMESPACE / name)
    if target.exists() and not force:
        raise ExportError(f"{target} exists; pass --force to replace it")

    data = load(dataset_id, view=parsed, root=root, images=images)
    assert isinstance(data, views.Transitions)
    sidecar = _sidecar(data, format, name, manifest.content_id, images)
    episodes = int(data.episode_ids[-1]) + 1 if len(data) else 0
    if format == "npz":
        path, side = _write_npz(data, target, sidecar, images)
    else:
        path, side = _write_minari(data, spec.domain, target_dir, name, sidecar, force, images)
    return Exported(format, path, side, name if format == "npz" else f"{MINARI_NAMESPACE}/{name}",
                    episodes, len(data))


def _check_writable(folder: Path) -> None:
    """Create `folder` if needed; refuse one that is not a writable directory, naming it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"cannot create the output folder {folder} ({exc.strerror or exc})") \
            from exc
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise ExportError(f"the output folder {folder} is not writable; choose another with --out")


def _sidecar(data: views.Transitions, format: str, name: str, sha256: str,
             images: bool) -> dict[str, Any]:
    from benchmark import __version__

    return {
        "rewardless_export": SIDECAR_VERSION,
        "format": format,
        "name": name if format == "npz" else f"{MINARI_NAMESPACE}/{name}",
        "dataset_id": data.dataset_id,
        "sha256": sha256,
        "view": data.view,
        "tasks": list(data.tasks),
        "images": images,
        "transitions": len(data),
        "rewardless_version": __version__,
        "rewards": "the reward of each row's own task where the view labels the row, NaN where "
                   "it does not",
    }


def columns(data: views.Transitions, *, images: bool = False) -> dict[str, np.ndarray]:
    """The D4RL-style arrays of `data` (the npz export's content).

    ``observations, actions, next_observations`` (N, ...) float32, ``rewards`` (N,) float32
    (own task, NaN where unlabeled), ``terminals`` / ``timeouts`` (N,) bool (terminated /
    truncated), ``task_ids, episode_ids`` (N,) int64, ``tasks`` (K,) str; ``reward_mask`` (N,)
    bool where the view labels only some rows; ``task_rewards`` (N, K) for ``oracle``;
    ``images`` (M, H, W, 3) uint8 with ``image_index, next_image_index`` (N,) int64 when asked.
    """
    own, task_rewards = _own_rewards(data)
    out = {
        "observations": data.observations,
        "actions": data.actions,
        "next_observations": data.next_observations,
        "rewards": own,
        "terminals": data.terminated,
        "timeouts": data.truncated,
        "task_ids": data.task_ids,
        "episode_ids": data.episode_ids,
        "tasks": np.array(data.tasks, dtype=np.str_),
    }
    if data.reward_mask is None or not data.reward_mask.all():
        out["reward_mask"] = (np.zeros(len(data), bool) if data.reward_mask is None
                              else data.reward_mask)
    if task_rewards is not None:
        out["task_rewards"] = task_rewards
    if images:
        if data.images is None or data.image_index is None or data.next_image_index is None:
            raise ExportError(f"{data.dataset_id} was loaded without images")
        out |= {"images": data.images, "image_index": data.image_index,
                "next_image_index": data.next_image_index}
    return out


def _own_rewards(data: views.Transitions) -> tuple[np.ndarray, np.ndarray | None]:
    """(own-task rewards (N,) with NaN where unlabeled, every task's (N, K) or None)."""
    if data.rewards is None:
        return np.full(len(data), np.nan, np.float32), None
    if data.rewards.ndim == 2:
        own = data.rewards[np.arange(len(data)), data.task_ids]
        return np.ascontiguousarray(own, np.float32), data.rewards
    return data.rewards, None


def _write_npz(data: views.Transitions, target: Path, sidecar: dict[str, Any],
               images: bool) -> tuple[Path, Path]:
    from benchmark.data.download import sha256_file
    from benchmark.files import atomic_file, write_atomic

    arrays = columns(data, images=images)
    side = target.with_suffix(".json")
    sidecar = {**sidecar, "file": target.name,
               "keys": {k: {"shape": list(v.shape), "dtype": v.dtype.str} for k, v in
                        arrays.items()}}
    try:
        with atomic_file(target) as f:
            np.savez(f, **arrays)
        sidecar["file_sha256"] = sha256_file(target)
        write_atomic(side, json.dumps(sidecar, indent=2) + "\n")
    except OSError as exc:
        target.unlink(missing_ok=True)  # never an npz without its sidecar
        raise ExportError(f"cannot write {target} ({exc.strerror or exc})") from exc
    except BaseException:
        target.unlink(missing_ok=True)
        raise
    return target, side


def _write_minari(data: views.Transitions, domain: str, root: Path, name: str,
                  sidecar: dict[str, Any], force: bool, images: bool) -> tuple[Path, Path]:
    """Build the Minari dataset in a staging folder under `root`, then rename it into place."""
    import gymnasium as gym
    import minari

    from benchmark import __version__, envs
    from benchmark.envs import sim

    record = envs.get(domain)
    full_id = f"{MINARI_NAMESPACE}/{name}"
    # The data were collected in the registered env (first task; the task switches at reset);
    # a method is evaluated in it behind the stability guard (evaluate.make_env). Minari records
    # both specs: recover_environment() and recover_environment(eval_env=True).
    env = gym.make(record.env_id, task=data.tasks[0], images=images)
    eval_spec = sim.guard(env).spec
    staging = Path(tempfile.mkdtemp(dir=root, prefix=".rewardless-export-"))
    final = root / full_id
    try:
        with _minari_root(staging):
            minari.create_dataset_from_buffers(
                dataset_id=full_id,
                buffer=list(_episodes(data, images)),
                env=env,
                eval_env=eval_spec,
                algorithm_name="rewardless behaviour policies (see the dataset card)",
                author="Rewardless",
                author_email="https://github.com/rewardless (issues)",
                code_permalink=f"rewardless {__version__}",
                description=(f"Rewardless {data.dataset_id} through view {data.view}, content "
                             f"sha256 {sidecar['sha256']}; tasks {', '.join(data.tasks)} "
                             "(an episode's task is its options['task'], the env's reset "
                             "option). Rewards are NaN where the view carries no label."),
                requirements=[f"rewardless=={__version__}"],
                jpeg_encoding=False,
            )
        built = staging / full_id
        with open(built / MINARI_SIDECAR, "w") as f:
            json.dump({**sidecar, "minari_version": minari.__version__}, f, indent=2)
        _place_namespaces(staging, root, full_id)
        final.parent.mkdir(parents=True, exist_ok=True)
        if final.exists() and force:
            os.replace(final, staging / "replaced")  # removed with the staging folder
        os.rename(built, final)
    except OSError as exc:
        raise ExportError(f"cannot write the Minari dataset {final} ({exc.strerror or exc})") \
            from exc
    finally:
        env.close()
        shutil.rmtree(staging, ignore_errors=True)
    return final, final / MINARI_SIDECAR


def _episodes(data: views.Transitions, images: bool = False) -> Iterator[Any]:
    """One Minari `EpisodeBuffer` per episode of `data` (rows of an episode are contiguous).

    With `images` the observations are the env's ``{"image", "state"}`` dict.
    """
    from minari.data_collector import EpisodeBuffer

    own, task_rewards = _own_rewards(data)
    bounds = np.flatnonzero(np.diff(data.episode_ids)) + 1
    for rows in np.split(np.arange(len(data)), bounds):
        if not len(rows):
            continue
        first, last = int(rows[0]), int(rows[-1]) + 1
        infos = None
        if task_rewards is not None:
            k = task_rewards.shape[1]
            infos = {"task_rewards": np.concatenate(
                [np.full((1, k), np.nan, np.float32), task_rewards[first:last]])}
        observations: Any = np.concatenate([data.observations[first:last],
                                            data.next_observations[last - 1 : last]])
        if images:
            frames = np.concatenate([data.image_index[first:last],
                                     data.next_image_index[last - 1 : last]])
            observations = {"image": data.images[frames], "state": observations}
        yield EpisodeBuffer(
            id=int(data.episode_ids[first]),
            options={"task": data.tasks[int(data.task_ids[first])]},
            observations=observations,
            actions=data.actions[first:last],
            rewards=own[first:last],
            terminations=data.terminated[first:last],
            truncations=data.truncated[first:last],
            infos=infos,
        )


@contextlib.contextmanager
def _minari_root(path: Path) -> Iterator[None]:
    """Point Minari (which reads only ``$MINARI_DATASETS_PATH``) at `path` for the block."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def _place_namespaces(staging: Path, root: Path, full_id: str) -> None:
    """Give `root` the namespace metadata files Minari made in `staging` where it has none."""
    from minari.namespace import NAMESPACE_METADATA_FILENAME

    parts = full_id.split("/")[:-1]
    for depth in range(1, len(parts) + 1):
        rel = Path(*parts[:depth]) / NAMESPACE_METADATA_FILENAME
        if (staging / rel).is_file() and not (root / rel).exists():
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(staging / rel, root / rel)
