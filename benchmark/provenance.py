"""Where a dataset or a result came from: code version, package versions, hardware."""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
import subprocess
from pathlib import Path

import benchmark
from benchmark import paths

#: The packages whose versions change data or scores; recorded in every file and result.
TRACKED_PACKAGES = (
    "rewardless", "numpy", "torch", "mujoco", "metaworld", "gymnasium", "gymnasium-robotics",
    "mcap", "opencv-python-headless",
)


@functools.cache
def code_version() -> str:
    """``git describe`` of the checkout this code runs from (``+dirty`` when modified).

    Falls back to the package version when the code is not in a git checkout (an installed wheel,
    even one installed into a venv inside some other git repository).
    """
    root = paths.checkout()
    if root is None:
        return f"v{benchmark.__version__}"
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty=+dirty", "--abbrev=12"],
            cwd=root, capture_output=True, text=True, timeout=10, check=True,
        )
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return f"v{benchmark.__version__}"


@functools.cache
def package_versions() -> dict[str, str]:
    """Installed versions of `TRACKED_PACKAGES` (``"missing"`` for those not installed)."""
    versions = {}
    for name in TRACKED_PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "missing"
    return versions


@functools.cache
def hardware() -> dict[str, str | int]:
    """CPU model, core count and platform of this machine."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count() or 0,
        "platform": platform.platform(),
        "python": platform.python_version(),
    }
