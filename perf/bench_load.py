"""Load rate of datasets from a warm file: transitions/s and MB/s, with the machine.

Usage: python perf/bench_load.py [--dataset ID ...] [--repeats N] [--out runs/perf/load.json]
A dataset missing from the cache is fetched or generated first (not timed).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from benchmark.data import dataset_dir, get, load, views
from benchmark.data.manifest import read_manifest
from benchmark.provenance import code_version, hardware, package_versions


def bench(dataset_id: str, repeats: int, verify: bool) -> dict:
    get(dataset_id, workers=2)
    manifest = read_manifest(dataset_dir(dataset_id) / "manifest.json")
    load(dataset_id, views.unlabeled(), verify=False)  # warm the page cache
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        data = load(dataset_id, views.labeled(), verify=verify)
        times.append(time.perf_counter() - t0)
    best = min(times)
    return {
        "dataset": dataset_id,
        "transitions": len(data),
        "file_mb": manifest.total_bytes / 1e6,
        "loaded_mb": data.nbytes / 1e6,
        "seconds_min": best,
        "seconds_median": sorted(times)[len(times) // 2],
        "transitions_per_s": len(data) / best,
        "file_mb_per_s": manifest.total_bytes / 1e6 / best,
        "sha256_checked": verify,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--dataset", action="append", default=None)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("runs/perf/load.json"))
    args = parser.parse_args()
    rows = []
    for did in args.dataset or ["doordrawer/multitask-v1"]:
        for verify in (False, True):
            rows.append(bench(did, args.repeats, verify))
    table = Table("dataset", "sha256", "transitions", "file MB", "s", "transitions/s", "MB/s",
                  title="load() from a warm file, labeled view")
    for r in rows:
        table.add_row(r["dataset"], "checked" if r["sha256_checked"] else "skipped",
                      f"{r['transitions']:,}", f"{r['file_mb']:.1f}", f"{r['seconds_min']:.3f}",
                      f"{r['transitions_per_s']:,.0f}", f"{r['file_mb_per_s']:.0f}")
    console = Console()
    console.print(table)
    hw = hardware()
    console.print(f"machine: {hw['cpu']}, {hw['cores']} cores; code {code_version()}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(
        {"bench": "load", "machine": hw, "code_version": code_version(),
         "packages": package_versions(), "results": rows}, indent=2))


if __name__ == "__main__":
    main()
