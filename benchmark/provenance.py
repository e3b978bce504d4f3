"""Where a dataset or a result came from: code version, package versions, hardware."""

from __future__ import annotations

import functools
import hashlib
import importlib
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


#: Tracked paths whose changes do not change what the code computes (git pathspecs): the logs
#: and checkpoints a running screen rewrites, results, tables and prose. Modified, they do not
#: make the code "+dirty".
NOT_CODE = (":(exclude)docs", ":(exclude)leaderboard", ":(exclude)runs", ":(exclude)*.md")


@functools.cache
def code_version() -> str:
    """``git describe`` of the checkout this code runs from (``+dirty`` when its code is modified).

    Modified files under `NOT_CODE` (a screen's log, committed results) do not count. Falls back
    to the package version when the code is not in a git checkout (an installed wheel, even one
    installed into a venv inside some other git repository).
    """
    root = paths.checkout()
    if root is None:
        return f"v{benchmark.__version__}"
    try:
        def git(*args: str) -> str:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                                  timeout=10, check=True).stdout.strip()

        describe = git("describe", "--always", "--abbrev=12")
        changed = git("status", "--porcelain", "--untracked-files=no", "--", ".", *NOT_CODE)
        return describe + ("+dirty" if changed else "")
    except (OSError, subprocess.SubprocessError):
        return f"v{benchmark.__version__}"


#: The library's own modules whose code decides a dataset's bytes (with the domain's folder).
GENERATOR_MODULES = ("data/episode.py", "data/format.py", "data/generation.py", "data/writer.py")


#: The one module of a domain's folder that does not decide its data: the suites' protocol numbers.
SUITES_MODULE = "suites.py"


def generator_files(domain: str) -> list[Path]:
    """The source files whose bytes `generator_version` hashes, in hashing order."""
    from benchmark import envs

    root = Path(benchmark.__file__).resolve().parent
    module = envs.get(domain).env_entry_point.partition(":")[0]
    folder = Path(importlib.import_module(module.rpartition(".")[0]).__file__).parent
    return [root / m for m in GENERATOR_MODULES] + sorted(
        f for f in folder.glob("*.py") if f.name != SUITES_MODULE)


@functools.cache
def generator_version(domain: str) -> str:
    """sha256 (16 hex digits) of the source code that generates `domain`'s data.

    The bytes of `GENERATOR_MODULES` and of every ``.py`` file of the domain's folder but
    `SUITES_MODULE` (`generator_files`), in sorted order. It, the spec and the package versions
    decide a dataset's bytes on one platform, so shards record it instead of the git state:
    regenerating at another commit, in a checkout with unrelated changes, or after a suite's
    protocol numbers changed, gives the same bytes.
    """
    digest = hashlib.sha256()
    for path in generator_files(domain):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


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
def check_device(device: str) -> None:
    """Refuse a torch device this machine cannot train on, saying why.

    Raises:
        ValueError: Not a torch device string, or a CUDA device without CUDA (or out of range).
    """
    import torch

    try:
        d = torch.device(device)
    except (RuntimeError, TypeError) as err:
        raise ValueError(f"device {device!r} is not a torch device (cpu, cuda, cuda:1)") from err
    if d.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(f"device {device!r}: this torch ({torch.__version__}) sees no CUDA "
                             "device; train on cpu, or install a CUDA build on a GPU machine")
        if d.index is not None and d.index >= torch.cuda.device_count():
            raise ValueError(f"device {device!r}: only {torch.cuda.device_count()} CUDA "
                             "device(s) here")
    elif d.type != "cpu":
        raise ValueError(f"device {device!r}: the runner trains on cpu or cuda")


def hardware(device: str = "cpu") -> dict[str, str | int]:
    """CPU model (name, vendor/family/model, kernel flags), cores and platform (and the GPU).

    `device`: a CUDA device adds ``device`` (its name, e.g. ``cuda:0 NVIDIA H100 80GB HBM3``);
    on cpu nothing is added, so CPU results keep the fields they always had.
    """
    from benchmark.numerics import cpu_identity

    ident = cpu_identity()
    cpu = ident["name"] if ident["name"] != "unknown" else (platform.processor() or "unknown")
    out: dict[str, str | int] = {
        "cpu": cpu,
        # "AMD EPYC" names a dozen generations: which one, and the flags that pick its kernels
        "cpu_id": f"{ident['vendor']} family {ident['family']} model {ident['model']} "
                  f"stepping {ident['stepping']}",
        "cpu_flags": ident["flags"],
        "cores": os.cpu_count() or 0,
        "platform": platform.platform(),
        "python": platform.python_version(),
    }
    if device.startswith("cuda"):
        import torch

        d = torch.device(device)
        index = d.index if d.index is not None else torch.cuda.current_device()
        out["device"] = f"cuda:{index} {torch.cuda.get_device_name(index)}"
    return out
