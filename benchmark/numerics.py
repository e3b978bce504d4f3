"""The numerics a run trained with: part of the experiment, recorded and compared, never guessed.

Two runs of one config and seed give the same bytes only with the same matmul dtype, the same
torch and the same CPU kernels (AVX2 and AVX-512 code paths round differently). So every result
records `of_run` (the effective dtype, torch's float32 matmul precision, the torch version and the
kernel-relevant instruction sets), a resume refuses a checkpoint made with other numerics
(`NumericsError`), and the tables never put results of two settings in one cell.

The dtype itself is a config field (``critic_matmul_dtype`` of the CQL-style learners), so it is in
the config hash. Until 2026-12-25 the reference profiles said ``"auto"`` there (bfloat16 where the
CPU had it in hardware), which made one table mix settings (issue 44). Those results recorded what
"auto" chose in every checkpoint's training scalars (``critic/bf16``, 1 or 0); `effective_config`
reads it back, so a result of "auto" counts as the setting it really ran, and one that switched
setting on a resume is refused as mixed.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from benchmark.configs import values_of
from benchmark.errors import RewardlessError

#: The config field that chooses the critics' matmul dtype (any depth of a method's config).
DTYPE_FIELD = "critic_matmul_dtype"
#: The only values a config may give it; anything else is a config error in the learner.
DTYPES = ("float32", "bfloat16")
#: The training scalar by which results of the retired "auto" recorded the dtype it chose.
AUTO_STAT = "critic/bf16"
#: CPU flags that select different kernels (and so different rounding) in torch's CPU backends.
KERNEL_FLAGS = ("avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "avx512_fp16",
                "amx_tile", "amx_bf16")


class NumericsError(RewardlessError):
    """A run would continue, or be scored, under numerics other than it was made with."""


@functools.cache
def cpu_identity() -> dict[str, str]:
    """Vendor, family, model, stepping, model name and kernel flags of this CPU (``/proc/cpuinfo``).

    Fields that cannot be read are ``"unknown"``; ``flags`` lists the `KERNEL_FLAGS` present.
    """
    fields = {"vendor_id": "vendor", "cpu family": "family", "model": "model",
              "stepping": "stepping", "model name": "name"}
    out = dict.fromkeys(fields.values(), "unknown")
    flags: set[str] = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = (part.strip() for part in line.partition(":"))
            if not key:
                break  # the first processor's block is enough
            if key in fields:
                out[fields[key]] = value
            elif key == "flags":
                flags = set(value.split())
    except OSError:
        pass
    out["flags"] = " ".join(f for f in KERNEL_FLAGS if f in flags)
    return out


def isa() -> str:
    """The instruction-set class torch's CPU kernels pick here, e.g. ``x86_64 avx2 fma avx512f``."""
    import platform

    return " ".join(filter(None, [platform.machine(), cpu_identity()["flags"]]))


def matmul_dtypes(config: Mapping[str, Any]) -> list[str]:
    """The values of every `DTYPE_FIELD` in a config dict (any depth), sorted; [] when none."""
    return sorted({str(v) for v in values_of(config, DTYPE_FIELD)})


def dtype_of(config: Mapping[str, Any]) -> str:
    """The config's dtype setting(s) joined by ``+``.

    ``float32`` for a method without one: its torch code runs in the default float32.
    """
    return "+".join(matmul_dtypes(config)) or "float32"


def of_run(config: Mapping[str, Any], device: str = "cpu") -> dict[str, str]:
    """The numerics a run of `config` trains with here: what its result and checkpoints record.

    ``matmul_dtype``: `dtype_of` the config; ``float32_matmul_precision``:
    torch's (``highest`` unless a method changed it); ``torch``;
    ``isa``: this CPU's kernel flags, or the CUDA device's name.
    """
    import torch

    where = isa()
    if str(device).startswith("cuda"):
        where = f"cuda {torch.cuda.get_device_name(torch.device(device))}"
    return {
        "matmul_dtype": dtype_of(config),
        "float32_matmul_precision": torch.get_float32_matmul_precision(),
        "torch": str(torch.__version__),
        "isa": where,
    }


def differences(made: Mapping[str, str], here: Mapping[str, str]) -> list[str]:
    """``"field: made -> here"`` for each field of two `of_run` records that differs."""
    return [f"{k}: {made.get(k, 'unrecorded')} -> {here.get(k, 'unrecorded')}"
            for k in sorted(set(made) | set(here)) if made.get(k) != here.get(k)]


def check_resume(checkpoint: str, made: Mapping[str, str], here: Mapping[str, str]) -> None:
    """Refuse to continue `checkpoint` (made with numerics `made`) under numerics `here`.

    Raises:
        NumericsError: Naming the checkpoint, both settings and each field that differs.
    """
    diff = differences(made, here)
    if diff:
        raise NumericsError(
            f"{checkpoint}: made with {_describe(made)}, this machine would continue it with "
            f"{_describe(here)} ({'; '.join(diff)}). One run never mixes numerics: resume it "
            "where it was made, or delete the checkpoint to start the run over here")


def _describe(n: Mapping[str, str]) -> str:
    return (f"{n.get('matmul_dtype')} matmuls (float32 precision "
            f"{n.get('float32_matmul_precision')}) on torch {n.get('torch')}, {n.get('isa')}")


def auto_choice(checkpoints: Iterable[tuple[int, Mapping[str, Any]]]) -> str:
    """What a retired ``"auto"`` setting ran, from the `AUTO_STAT` of each checkpoint's scalars.

    `checkpoints`: (step, training scalars) of each checkpoint, in order.

    Raises:
        NumericsError: The scalar is missing (unknown setting) or changed between checkpoints
            (the run resumed on another machine: two settings in one run).
    """
    seen: dict[str, int] = {}
    for step, train in checkpoints:
        value = train.get(AUTO_STAT)
        if value is None:
            raise NumericsError(f"config says {DTYPE_FIELD} = 'auto' but the checkpoint at "
                                f"step {step} does not record what it chose ({AUTO_STAT})")
        seen.setdefault("bfloat16" if value >= 0.5 else "float32", step)
        if 0.0 < value < 1.0:
            raise NumericsError(f"{AUTO_STAT} = {value:g} at step {step}: float32 and "
                                "bfloat16 updates in one checkpoint")
    if len(seen) > 1:
        (a, sa), (b, sb) = sorted(seen.items(), key=lambda kv: kv[1])
        raise NumericsError(f"trained with mixed numerics: {a} from step {sa}, {b} from step "
                            f"{sb} ({DTYPE_FIELD} = 'auto' resumed on another machine)")
    if not seen:
        raise NumericsError(f"config says {DTYPE_FIELD} = 'auto' and there is no checkpoint to "
                            "show what it chose")
    return next(iter(seen))


def effective_config(config: Mapping[str, Any],
                     checkpoints: Iterable[tuple[int, Mapping[str, Any]]]) -> dict[str, Any]:
    """`config` with each retired ``"auto"`` dtype replaced by what the run's records show it ran.

    `checkpoints`: as `auto_choice` takes them, read only where the config says "auto" (a
    generator costs nothing for the others). A config without "auto" comes back as it is (a
    copy). Raises `NumericsError` (`auto_choice`).
    """
    choice: list[str] = []

    def walk(d: Mapping[str, Any]) -> dict[str, Any]:
        out = {}
        for key, value in d.items():
            if isinstance(value, Mapping):
                out[key] = walk(value)
            elif key == DTYPE_FIELD and value == "auto":
                if not choice:
                    choice.append(auto_choice(checkpoints))
                out[key] = choice[0]
            else:
                out[key] = value
        return out

    return walk(config)


def label(result: Any) -> str:
    """The numeric setting a result was made with, as tables name it (``float32``, ``bfloat16``).

    `result`: a `benchmark.results.RunResult`. Its recorded `of_run` where present, else its
    effective config's dtype; ``"mixed"`` where `effective_config` refuses.
    """
    if result.numerics is not None:
        return result.numerics["matmul_dtype"]
    try:
        config = effective_config(result.config, ((c.step, c.train) for c in result.checkpoints))
    except NumericsError:
        return "mixed"
    return dtype_of(config)
