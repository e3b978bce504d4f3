"""Process-level settings of the runner."""

import os
import subprocess
import sys

FAULTS = """
import resource, sys
from dataclasses import replace
import torch
from baselines.learners.cql import CQL, Config
if sys.argv[1] == "keep":
    from benchmark.processes import keep_freed_memory
    assert keep_freed_memory() and keep_freed_memory()  # glibc here; idempotent
torch.set_num_threads(1)
learner = CQL(43, 4, replace(Config(), hidden_dims=(256, 256), num_samples=4), seed=0)
b = 256
batch = {"observations": torch.randn(b, 43), "actions": torch.rand(b, 4) * 2 - 1,
         "rewards": torch.zeros(b), "next_observations": torch.randn(b, 43),
         "terminated": torch.zeros(b)}
for _ in range(3):
    learner.update(batch)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(10):
    learner.update(batch)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str) -> int:
    # glibc's mmap threshold starts at 128 KiB and then moves with the sizes freed (dynamic
    # threshold), so how many of the update's 6.8 MB buffers stay mmapped by default depended on
    # the process's history: 10k-46k faults per 10 updates across runs. Setting the threshold to
    # its initial value pins it (mallopt(3)), so "default" is glibc's allocator before that drift,
    # every time (measured 143k); keep_freed_memory then turns mmap off whatever the threshold.
    env = {**os.environ, "MALLOC_MMAP_THRESHOLD_": "131072"}
    out = subprocess.run([sys.executable, "-c", FAULTS, mode], capture_output=True, text=True,
                         timeout=120, check=True, env=env)
    return int(out.stdout)


def test_keep_freed_memory_stops_the_updates_buffers_from_being_faulted_in_again():
    default, kept = _faults("default"), _faults("keep")
    assert default > 20_000  # cpu-shape CQL updates: freed buffers unmapped, faulted in again
    assert kept < default / 5  # measured 143k vs 1.7k page faults over 10 updates
