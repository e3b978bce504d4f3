"""Dataset specs: the versioned recipe of every dataset, read from ``datasets/<ns>/<name>-vN/``.

A spec file that misspells a key is rejected (pydantic ``extra="forbid"``): a typo must fail, not
silently change the data.
"""

from __future__ import annotations

import hashlib
import re
import tomllib
from functools import cache
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from benchmark import paths
from benchmark.data.episode import Behaviour
from benchmark.errors import DatasetError, unknown

ID_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_-]*/[a-z0-9][a-z0-9_-]*-v[0-9]+$")


def datasets_root() -> Path:
    """The ``datasets/`` folder of specs, cards and manifests, in a checkout or a wheel."""
    return paths.datasets_root()


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class BehaviourSpec(_Strict):
    """One behaviour policy of a group and its share of the group's episodes."""

    policy: str
    noise: float = Field(0.0, ge=0.0)
    weight: float = Field(1.0, gt=0.0)
    params: dict[str, float] = Field(default_factory=dict)

    def to_behaviour(self) -> Behaviour:
        """The `Behaviour` handed to a domain's roller."""
        return Behaviour(self.policy, self.noise, self.weight, tuple(sorted(self.params.items())))


class GroupSpec(_Strict):
    """Episodes of one task under one behaviour mixture."""

    task: str
    episodes: int | None = Field(None, gt=0)
    examples: int | None = Field(None, gt=0)
    behaviours: list[BehaviourSpec] = Field(min_length=1)


class DatasetSpec(_Strict):
    """A dataset version: domain, tasks and behaviour groups, seed, shard size."""

    id: str
    kind: Literal["transitions", "success_examples"] = "transitions"
    domain: str
    images: bool = False
    seed: int = Field(ge=0)
    episodes_per_shard: int = Field(20, gt=0)
    description: str = ""
    groups: list[GroupSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> DatasetSpec:
        if not ID_PATTERN.match(self.id):
            raise ValueError(f"id {self.id!r} is not of the form namespace/name-vN")
        from benchmark import envs

        try:
            tasks = envs.get(self.domain).tasks
        except KeyError as err:
            raise ValueError(err.args[0]) from None
        for g in self.groups:
            if g.task not in tasks:
                raise ValueError(f"group task {g.task!r} is not a {self.domain} task {tasks}")
            count = g.examples if self.kind == "success_examples" else g.episodes
            other = g.episodes if self.kind == "success_examples" else g.examples
            if count is None or other is not None:
                want = "examples" if self.kind == "success_examples" else "episodes"
                raise ValueError(f"group {g.task!r}: a {self.kind} spec sets `{want}` only")
        return self

    @property
    def tasks(self) -> tuple[str, ...]:
        """All tasks of the domain, in task-id order (also those without a group)."""
        from benchmark import envs

        return envs.get(self.domain).tasks

    @property
    def folder(self) -> Path:
        """The spec's folder under ``datasets/``."""
        return datasets_root() / self.id

    @property
    def hash(self) -> str:
        """sha256 of the spec file's bytes: any edit makes shards of the old spec stale."""
        return hashlib.sha256((self.folder / "spec.toml").read_bytes()).hexdigest()


def available_ids() -> list[str]:
    """Every dataset id with a spec under ``datasets/``."""
    root = datasets_root()
    return sorted(str(p.parent.relative_to(root)) for p in root.glob("*/*/spec.toml"))


@cache
def get_spec(dataset_id: str) -> DatasetSpec:
    """Read and validate the spec of `dataset_id`.

    Raises:
        DatasetError: for an unknown id (with the closest known ids) or an invalid spec file.
    """
    path = datasets_root() / dataset_id / "spec.toml"
    if not ID_PATTERN.match(dataset_id) or not path.is_file():
        raise DatasetError(unknown("dataset id", dataset_id, available_ids()))
    try:
        raw = tomllib.loads(path.read_text())
        spec = DatasetSpec.model_validate(raw)
    except (tomllib.TOMLDecodeError, ValidationError) as exc:
        raise DatasetError(f"{path}: invalid dataset spec:\n{exc}") from exc
    if spec.id != dataset_id:
        raise DatasetError(f"{path}: spec id {spec.id!r} does not match its folder {dataset_id!r}")
    return spec
