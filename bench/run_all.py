"""`make bench`: every throughput benchmark, one after another, results under runs/bench/.

Benchmarks are measurements, not tests: they print numbers with the machine that produced them
and never fail on a threshold.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHES = [
    ("load", ["bench_load.py"]),
    ("render", ["bench_render.py"]),
    ("cql", ["bench_cql.py"]),  # paper settings: 3x256, 16 samples per source
    # The setting the cpu profile trains with (baselines/configs/doordrawer-cpu.toml).
    ("cql-cpu", ["bench_cql.py", "--samples", "4", "--hidden", "256,256",
                 "--out", "runs/bench/cql-cpu.json"]),
    ("data-sharing", ["bench_data_sharing.py", "--profile", "cpu", "--steps", "60"]),
    # ACL: its first update runs the cpu profile's 20k pretraining steps (~10-15 min), then No
    # Sharing's update on the 128-d embedding.
    ("acl", ["bench_data_sharing.py", "--profile", "cpu", "--steps", "60", "--methods", "acl"]),
    # Image updates (CEBORL, CQL) through DrQ's conv encoder, multimodal paper configs, 1 thread.
    ("images", ["bench_images.py"]),
    # The example-based learners on the state at App. B.2's sizes and at the multimodal cpu ones.
    ("example-based", ["bench_example_based.py"]),
    # Where the cpu update's time goes, with glibc's default malloc and with the runner's setting.
    ("profile-default", ["profile_cql.py", "--allocator", "default",
                         "--out", "runs/bench/cql_profile-default.json"]),
    ("profile-keep", ["profile_cql.py", "--allocator", "keep",
                      "--out", "runs/bench/cql_profile-keep.json"]),
    # The AntMaze goal reacher's training: env, SAC updates, our loop vs stable-baselines3.
    ("ant-reacher", ["bench_ant_reacher.py"]),
]


def main() -> int:
    only = set(sys.argv[1:])
    failed = []
    for name, argv in BENCHES:
        if only and name not in only:
            continue
        script = HERE / argv[0]
        if not script.is_file():
            print(f"[bench] {name}: {script.name} not present, skipped")
            continue
        print(f"\n[bench] {name}", flush=True)
        env = dict(os.environ, PYTHONPATH=str(HERE.parent))
        if subprocess.call([sys.executable, str(script), *argv[1:]], env=env) != 0:
            failed.append(name)
    if failed:
        print(f"[bench] failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
