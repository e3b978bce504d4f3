"""Experiment plans -> a local process pool (default) or Ray, with the same plan.

    from benchmark.runner import plan, execute
    runs = plan("smoke", ["doordrawer"], ["bc"])
    execute(runs, workers=2)                  # or execute(runs, ray=True, ray_address=None)

Finished runs are skipped; an interrupted run resumes from its last checkpoint. `execute` is
imported on first use, so that the command line (which mounts ``benchmark.runner.cli``) does not
pay for torch before a command needs it.
"""

from __future__ import annotations

from typing import Any

from benchmark.runner.plan import RunSpec, pending, plan, replaced

__all__ = ["RunSpec", "execute", "pending", "plan", "replaced"]


def __getattr__(name: str) -> Any:
    if name == "execute":
        from benchmark.runner.backends import execute

        return execute
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
