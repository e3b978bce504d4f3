"""Where Rewardless finds its shipped files and where it writes: the one place that knows.

The package runs either from a checkout (a clone, editable install or not) or from an installed
wheel. In a checkout, the defaults are the repository's own folders, as the README documents; an
installed package writes under ``./rewardless/`` in the current working directory instead of next
to itself in ``site-packages``. An argument beats its environment variable, which beats the
default. "results" are the reference baselines' (committed in a checkout); "own results" are
where `rewardless run` puts any other method's by default (a researcher's own, never tracked):

    what         variable             in a checkout         installed
    results      $REWARDLESS_RESULTS  leaderboard/results   ./rewardless/results
    own results  $REWARDLESS_OWN_RESULTS  runs/results      ./rewardless/own-results
    tables       $REWARDLESS_TABLES   leaderboard/tables    ./rewardless/tables
    checkpoints  $REWARDLESS_RUNS     runs/checkpoints      ./rewardless/checkpoints
    submissions  $REWARDLESS_SUBMISSIONS  leaderboard/submissions  ./rewardless/submissions
    site         $REWARDLESS_SITE     leaderboard/site      ./rewardless/site
    reproductions $REWARDLESS_REPRODUCE  runs/reproduce     ./rewardless/reproduce

Dataset specs, cards and reference manifests are read from the checkout's ``datasets/`` or, in a
wheel, from the same files shipped as the package data ``rewardless_datasets`` (``setup.py`` maps
the folder; it is no Python package of its own, so that it never shadows Hugging Face's
``datasets``). The data files themselves live in the cache (`benchmark.data.cache`).
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

#: The folder holding the ``benchmark`` package: a checkout's root, or ``site-packages``.
PACKAGE_PARENT = Path(__file__).resolve().parent.parent
#: The importable name under which a wheel ships the checkout's ``datasets/`` folder.
DATASETS_PACKAGE = "rewardless_datasets"
#: The folder, relative to the working directory, that an installed package writes into.
OUTPUT_DIR = "rewardless"

RESULTS_VAR = "REWARDLESS_RESULTS"
OWN_RESULTS_VAR = "REWARDLESS_OWN_RESULTS"
TABLES_VAR = "REWARDLESS_TABLES"
RUNS_VAR = "REWARDLESS_RUNS"
SUBMISSIONS_VAR = "REWARDLESS_SUBMISSIONS"
SITE_VAR = "REWARDLESS_SITE"
REPRODUCE_VAR = "REWARDLESS_REPRODUCE"


def checkout() -> Path | None:
    """The repository root this code runs from, or None when it runs as an installed package."""
    root = PACKAGE_PARENT
    markers = (root / "pyproject.toml").is_file() and (root / "datasets").is_dir()
    return root if markers and (root / "leaderboard").is_dir() else None


def datasets_root() -> Path:
    """The folder of dataset specs, cards and reference manifests (``<ns>/<name>-vN/``).

    Raises:
        FileNotFoundError: neither a checkout nor an installed ``rewardless_datasets`` was found.
    """
    root = checkout()
    if root is not None:
        return root / "datasets"
    spec = importlib.util.find_spec(DATASETS_PACKAGE)
    for location in (spec.submodule_search_locations or []) if spec else []:
        return Path(location)
    raise FileNotFoundError(
        f"no datasets/ folder: not in a checkout ({PACKAGE_PARENT}) and no package data "
        f"{DATASETS_PACKAGE!r} installed; reinstall rewardless")


def _root(override: str | os.PathLike[str] | None, variable: str, in_checkout: tuple[str, ...],
          installed: str) -> Path:
    """`override`, else the variable's value, else the checkout's folder, else ``./rewardless/``."""
    if override is not None:
        return Path(override)
    if os.environ.get(variable):
        return Path(os.environ[variable]).expanduser().absolute()
    root = checkout()
    if root is not None:
        return root.joinpath(*in_checkout)
    return Path.cwd() / OUTPUT_DIR / installed


def results_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Root of the ``<profile>/<suite>/<method>/...`` result files (see the module docstring)."""
    return _root(override, RESULTS_VAR, ("leaderboard", "results"), "results")


def own_results_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Root of the results of methods that are not reference baselines (module docstring)."""
    return _root(override, OWN_RESULTS_VAR, ("runs", "results"), "own-results")


def tables_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Root of the rendered ``<profile>/`` tables (see the module docstring)."""
    return _root(override, TABLES_VAR, ("leaderboard", "tables"), "tables")


def runs_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Root of the resumable run checkpoints (see the module docstring)."""
    return _root(override, RUNS_VAR, ("runs", "checkpoints"), "checkpoints")


def submissions_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Root of the accepted outside submissions, one ``<method>/`` bundle each."""
    return _root(override, SUBMISSIONS_VAR, ("leaderboard", "submissions"), "submissions")


def site_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Where ``rewardless leaderboard build`` writes the static site (rebuilt, not committed)."""
    return _root(override, SITE_VAR, ("leaderboard", "site"), "site")


def reproductions_root(override: str | os.PathLike[str] | None = None) -> Path:
    """Where ``rewardless reproduce`` retrains (``results/``, ``tables/``); never the committed."""
    return _root(override, REPRODUCE_VAR, ("runs", "reproduce"), "reproduce")
