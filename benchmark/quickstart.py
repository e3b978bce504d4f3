"""One call from a suite to its evaluation env and its dataset, for a script or a notebook.

    import benchmark
    env, data = benchmark.make_env_and_dataset("doordrawer", profile="cpu", view="labeled")

OGBench's ``make_env_and_datasets`` in Rewardless's terms: the env is the one the protocol
evaluates on (`benchmark.evaluate.make_env`, behind the same stability guard), the data is the
view a method declaring `view` is handed by the runner (`benchmark.data.views.for_run`), loaded
from the protocol's dataset, fetched first (downloaded or regenerated) when it is not in the cache.
Scores for a table still come only from ``rewardless run``; this is for looking and prototyping.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from benchmark.data import views

if TYPE_CHECKING:
    import gymnasium as gym

    from benchmark.data.views import Transitions


def make_env_and_dataset(
    suite: str,
    task: str | None = None,
    *,
    profile: str = "cpu",
    view: str | views.View = "labeled",
    root: Path | None = None,
    fetch: bool = True,
    progress: bool = True,
) -> tuple[gym.Env, Transitions]:
    """The evaluation env of `suite` at `profile` and its dataset through `view`.

    Args:
        suite: A registered suite (``"toy"``, ``"doordrawer"``, ``"multimodal"``).
        task: The task the env starts on (default: the suite's first; every env switches task at
            ``reset(options={"task": ...})``). With ``view="labeled_task"`` only its rows are
            labeled.
        profile: ``"smoke"``, ``"cpu"`` or ``"paper"``; decides the dataset (smoke reads the tiny
            ones) and whether observations include images.
        view: A method's view name (``"unlabeled"``, ``"labeled_task"``, ``"labeled"``,
            ``"oracle"``), any view string (``"labeled:door-open"``) or a `views` object.
        root: Data cache root (default ``$REWARDLESS_DATA``, see `benchmark.data.cache_root`).
        fetch: Download or regenerate the dataset when it is missing (False: raise instead).
        progress: Show download / generation progress on stderr.

    Returns:
        ``(env, data)``: a gymnasium env (close it when done) and a `benchmark.data.Transitions`.

    Raises:
        KeyError: Unknown suite or profile (the message lists the known ones).
        ValueError: Unknown task or view.
        benchmark.errors.DatasetError: The dataset is missing (``fetch=False``) or damaged.
    """
    from benchmark import protocol as protocol_mod
    from benchmark.data import catalog, load
    from benchmark.evaluate import make_env

    protocol = protocol_mod.get(suite, profile)
    if task is not None and task not in protocol.tasks:
        raise ValueError(f"unknown task {task!r} of suite {suite!r}; tasks: {protocol.tasks}")
    if isinstance(view, str) and view in ("unlabeled", "labeled_task", "labeled", "oracle"):
        resolved: views.View = views.for_run(view, task)
    else:
        resolved = views.parse(view)
    if fetch:
        with _progress(protocol.dataset_id, enabled=progress) as callbacks:
            catalog.get(protocol.dataset_id, root=root, **callbacks)
    data = load(protocol.dataset_id, view=resolved, root=root, images=protocol.images)
    if not isinstance(data, views.Transitions):  # a success-examples view was asked for
        raise ValueError(f"view {view!r} is not a transitions view; use benchmark.data.load for "
                         "success examples")
    return make_env(protocol, task), data


@contextmanager
def _progress(dataset_id: str, *, enabled: bool) -> Iterator[dict]:
    """`catalog.get`'s callbacks: one rich progress display (MB downloaded, files made) or none."""
    if not enabled:
        yield {}
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn

    console = Console(file=sys.stderr)
    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[amount]}"))
    with Progress(*columns, console=console, transient=True) as bars:
        dl = bars.add_task(f"downloading {dataset_id}", total=None, visible=False, amount="")
        gen = bars.add_task(f"generating {dataset_id}", total=None, visible=False, amount="")
        received = 0

        def on_bytes(n: int) -> None:
            nonlocal received
            received += n
            bars.update(dl, visible=True, amount=f"{received / 1e6:.1f} MB")

        def on_shard(name: str, done: int, total: int) -> None:
            bars.update(gen, completed=done, total=total, visible=True,
                        amount=f"{done}/{total} files")
            if not console.is_terminal:  # a log gets one line per file, not redraws
                console.print(f"generating {dataset_id}: {done}/{total} files ({name})",
                              highlight=False)

        yield {"on_bytes": on_bytes, "on_shard": on_shard,
               "log": lambda line: console.print(line, highlight=False)}
