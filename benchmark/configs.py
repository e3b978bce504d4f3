"""Per-suite, per-profile overrides of a method's config, kept as data files the method declares.

A method decorated with ``@method(..., configs="mypkg.configs")`` names a package whose files
``<suite>-<profile>.toml`` change its paper defaults for that suite and profile only; without a
file (or without ``configs``) a method runs its own defaults. A file may serve several methods
(the reference baselines share ``baselines.configs``) and has two kinds of tables:

    [all.cql]              # merged into the `cql` field of every method declaring this package
    num_samples = 4        #   whose Config has that field
    [methods.vice]         # one method, by registered name
    classifier_steps = 500

Nested tables reach nested config dataclasses. A file is checked when first read: every key must
be a field (a typo is an error naming the file, table and key), every value of the field's type
(pydantic, strict: ``hidden_dims = 256`` for a tuple is an error), every ``[methods.X]`` a method
that declares the package, and every top-level key of ``[all]`` a field of at least one of them.
The resolved config is what the result file records (``config`` and ``config_hash``), so a run
made before an override changed is stale and reruns.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import json
import tomllib
from collections.abc import Callable, Mapping
from functools import cache
from typing import Any

from pydantic import TypeAdapter, ValidationError

from benchmark.errors import RewardlessError


class ConfigFileError(RewardlessError, ValueError):
    """An override file with an unknown field, table or method, or a value of the wrong type."""


def to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict of a config dataclass (tuples become lists)."""
    return json.loads(json.dumps(dataclasses.asdict(config), default=list))


def values_of(config: Mapping[str, Any], field: str) -> list[Any]:
    """The value of every `field` in a config dict, at any depth (nested configs), in order."""
    found: list[Any] = []
    for key, value in config.items():
        if isinstance(value, Mapping):
            found += values_of(value, field)
        elif key == field:
            found.append(value)
    return found


def build(cls: type, *layers: tuple[Mapping[str, Any], str]) -> Any:
    """Config `cls`: its defaults, then each layer of overrides merged in, keys and types checked.

    Args:
        cls: A frozen config dataclass (nested config dataclasses allowed).
        layers: ``(values, where)`` pairs, applied in order: field -> value, or field -> table for
            a nested config dataclass; `where` (file and table) is named in error messages.

    Raises:
        ConfigFileError: An unknown key, a table for a plain field, or a value of the wrong type.
    """
    merged = to_dict(cls())
    for values, where in layers:
        merged = _merge(merged, cls, values, where)
    try:
        return _adapter(cls).validate_json(json.dumps(merged), strict=True)
    except ValidationError as err:
        where = " + ".join(w for _, w in layers)
        problems = "; ".join(
            f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']} "
            f"(got {_value_at(merged, e['loc'])!r})" for e in err.errors())
        raise ConfigFileError(f"{where}: {problems}") from None


def _merge(base: dict[str, Any], cls: type, values: Mapping[str, Any], where: str) -> dict:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    out = dict(base)
    for key, value in values.items():
        if key not in fields:
            raise ConfigFileError(f"{where}: {cls.__qualname__} has no field {key!r}; "
                                  f"fields are {sorted(fields)}")
        default = getattr(cls(), key)
        if dataclasses.is_dataclass(default):
            if not isinstance(value, Mapping):
                raise ConfigFileError(f"{where}: {key!r} is a table of settings, got {value!r}")
            out[key] = _merge(base[key], type(default), value, f"{where}.{key}")
        elif isinstance(value, Mapping):
            raise ConfigFileError(f"{where}: {key!r} is a single setting, got a table {value!r}")
        else:
            out[key] = value
    return out


def _value_at(values: Mapping[str, Any], loc: tuple) -> Any:
    node: Any = values
    for part in loc:
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            return "<default>"
    return node


@cache
def _adapter(cls: type) -> TypeAdapter:
    return TypeAdapter(cls)


def override_file(package: str, suite: str, profile: str) -> Any:
    """The override file of `suite` at `profile` in `package` (a path that may not exist)."""
    return importlib.resources.files(package) / f"{suite}-{profile}.toml"


#: Readers of an override package: package -> {method name: method} of every installed method
#: that declares it (`benchmark.agent.run_config` passes the registry's; this module sits below
#: the registry and knows no methods of its own).
Readers = Callable[[str], Mapping[str, Any]]


def resolve(method: Any, suite: str, profile: str, readers: Readers) -> Any:
    """The config `method` runs with on `suite` at `profile`: defaults, then its file's overrides.

    Args:
        method: A `benchmark.agent.Method`.
        suite: Suite name.
        profile: Profile name.
        readers: The methods reading each override package; the first time a file is used,
            every one of them is checked against it (a key that fits none is a typo).

    Raises:
        ConfigFileError: The method's override file for this suite and profile is invalid.
    """
    if method.configs is None:
        return method.build_config()
    data = _read(method.configs, suite, profile)
    if data is None:
        return method.build_config()
    path = override_file(method.configs, suite, profile)
    key = (method.configs, suite, profile)
    if _CHECKED.get(key) is not data:  # once per file as read (a re-read file is checked again)
        _check(path, method.configs, data, readers(method.configs))
        _CHECKED[key] = data
    return build(method.config, *_layers(data, method.name, method.config, path))


#: The parsed file each (package, suite, profile) was last checked as (`resolve`).
_CHECKED: dict[tuple[str, str, str], dict[str, Any]] = {}


def _layers(data: dict[str, Any], name: str, cls: type, path: Any) -> list[tuple[dict, str]]:
    """The file's layers for one method: the [all] keys its Config has, then [methods.<name>]."""
    fields = {f.name for f in dataclasses.fields(cls)}
    shared = {k: v for k, v in data.get("all", {}).items() if k in fields}
    return [(shared, f"{path} [all]"), (data.get("methods", {}).get(name, {}),
                                        f"{path} [methods.{name}]")]


@cache
def _read(package: str, suite: str, profile: str) -> dict[str, Any] | None:
    """The parsed file (its tables checked; its fields by `resolve`), or None; once per file."""
    path = override_file(package, suite, profile)
    if not path.is_file():
        return None
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ConfigFileError(f"{path}: not valid TOML: {err}") from err
    unknown = sorted(set(data) - {"all", "methods"})
    if unknown:
        raise ConfigFileError(f"{path}: unknown table(s) {unknown}; expected [all], [methods.X]")
    return data


def _check(path: Any, package: str, data: dict[str, Any], served: Mapping[str, Any]) -> None:
    unknown = sorted(set(data.get("methods", {})) - set(served))
    if unknown:
        raise ConfigFileError(f"{path}: [methods] names method(s) {unknown} that do not read "
                              f"{package}; those that do: {sorted(served)}")
    known = {f.name for m in served.values() for f in dataclasses.fields(m.config)}
    unused = sorted(set(data.get("all", {})) - known)
    if unused:
        raise ConfigFileError(f"{path}: [all] key(s) {unused} are no field of a method "
                              f"reading {package}")
    for name, m in served.items():  # every type checked now, not at the first run that uses it
        build(m.config, *_layers(data, name, m.config, path))
