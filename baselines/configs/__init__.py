"""Per-suite, per-profile config overrides of the reference baselines, kept as data files.

A file ``<suite>-<profile>.toml`` here changes the paper defaults of the baselines' `Config`s for
that suite and profile only; without a file every baseline runs its paper defaults. Two tables:

    [all.cql]              # merged into the `cql` field of every baseline whose Config has one
    num_samples = 4
    [methods.vice]         # one method, by registered name
    classifier_steps = 500

Nested tables reach nested config dataclasses; lists become tuples where the default is a tuple.
Every key must be a field (a typo is an error naming the file), every ``[methods.X]`` a registered
method, and every top-level key of ``[all]`` a field of at least one baseline's Config. The resolved
config is what the result file records (``config`` and ``config_hash``), so a run made before an
override changed is stale and reruns.

Only the suite's own baselines are overridden: an outside method (``module:factory``) always gets
exactly its own defaults.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent


class ConfigFileError(ValueError):
    """An override file that names a field, table or method that does not exist."""


def path_for(suite: str, profile: str) -> Path:
    """Where the overrides of `suite` at `profile` live (the file may not exist)."""
    return HERE / f"{suite}-{profile}.toml"


@cache
def _read(path: Path) -> dict[str, Any]:
    """The parsed and checked file (once per path and process: resolve runs per run/result)."""
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ConfigFileError(f"{path}: not valid TOML: {err}") from err
    unknown = sorted(set(data) - {"all", "methods"})
    if unknown:
        raise ConfigFileError(f"{path}: unknown table(s) {unknown}; expected [all], [methods.X]")
    _check(path, data)
    return data


def apply(config: Any, overrides: Mapping[str, Any], where: str) -> Any:
    """`config` with `overrides` merged in, recursively; unknown keys raise `ConfigFileError`.

    Args:
        config: A (frozen) config dataclass instance.
        overrides: Field -> value, or field -> table for a nested config dataclass.
        where: Named in error messages (file and table).
    """
    fields = {f.name for f in dataclasses.fields(config)}
    changes = {}
    for key, value in overrides.items():
        if key not in fields:
            raise ConfigFileError(
                f"{where}: {type(config).__qualname__} has no field {key!r}; "
                f"fields are {sorted(fields)}")
        current = getattr(config, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, Mapping):
                raise ConfigFileError(f"{where}: {key!r} is a table of settings, got {value!r}")
            value = apply(current, value, f"{where}.{key}")
        elif isinstance(current, tuple):
            value = tuple(value)
        changes[key] = value
    return dataclasses.replace(config, **changes)


def _check(path: Path, data: dict[str, Any]) -> None:
    from baselines.registry import METHODS
    from benchmark.agent import load_method

    unknown = sorted(set(data.get("methods", {})) - set(METHODS))
    if unknown:
        raise ConfigFileError(f"{path}: [methods] names unregistered method(s) {unknown}")
    known = {f.name for t in METHODS.values() for f in dataclasses.fields(load_method(t).config)}
    unused = sorted(set(data.get("all", {})) - known)
    if unused:
        raise ConfigFileError(f"{path}: [all] key(s) {unused} are no baseline's config field")


def is_baseline(method: Any) -> bool:
    """Whether `method` is the registered baseline of its name (not an outside namesake)."""
    from baselines.registry import METHODS

    target = METHODS.get(method.name)
    return target is not None and target.partition(":")[0] == method.make.__module__


def resolve(method: Any, suite: str, profile: str) -> Any:
    """The config `method` runs with on `suite` at `profile`: defaults, then the file's overrides.

    Args:
        method: A `benchmark.agent.Method`.
        suite: Suite name.
        profile: Profile name.
    """
    config = method.build_config()
    path = path_for(suite, profile)
    if not path.exists() or not is_baseline(method):
        return config
    data = _read(path)
    shared = {k: v for k, v in data.get("all", {}).items()
              if k in {f.name for f in dataclasses.fields(config)}}
    config = apply(config, shared, f"{path} [all]")
    return apply(config, data.get("methods", {}).get(method.name, {}),
                 f"{path} [methods.{method.name}]")
