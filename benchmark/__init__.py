"""Rewardless: reproducible offline RL without rewards.

``import benchmark`` stays light (no torch, MuJoCo or gymnasium): the one top-level function,
`make_env_and_dataset`, is imported from `benchmark.quickstart` when first used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = ["__version__", "make_env_and_dataset"]

if TYPE_CHECKING:
    from benchmark.quickstart import make_env_and_dataset


def __getattr__(name: str) -> Any:
    if name == "make_env_and_dataset":
        from benchmark.quickstart import make_env_and_dataset

        return make_env_and_dataset
    raise AttributeError(f"module 'benchmark' has no attribute {name!r}")
