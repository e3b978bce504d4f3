"""`make bench`: every throughput benchmark, one after another, results under runs/perf/.

Benchmarks are measurements, not tests: they print numbers with the machine that produced them
and never fail on a threshold. ``--quick`` runs each for about a second on the tiny datasets
(`QUICK`, written under ``runs/perf/quick/``): tests/perf/test_bench_scripts.py does, so that no
script rots unnoticed; its numbers mean nothing.

    python perf/run_all.py [NAME ...] [--quick]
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
                 "--out", "runs/perf/cql-cpu.json"]),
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
                         "--out", "runs/perf/cql_profile-default.json"]),
    ("profile-keep", ["profile_cql.py", "--allocator", "keep",
                      "--out", "runs/perf/cql_profile-keep.json"]),
    # The AntMaze goal reacher's training: env, SAC updates, our loop vs stable-baselines3.
    ("ant-reacher", ["bench_ant_reacher.py"]),
]

#: Arguments that make each benchmark a seconds-long run on data a test machine has (the tiny
#: sets, the toy suite); ``{out}`` is a folder for its output files. Every name of `BENCHES` has
#: an entry (the test checks).
QUICK: dict[str, list[str]] = {
    "load": ["--dataset", "toy/reach-v1", "--repeats", "1", "--out", "{out}/load.json"],
    "render": ["--steps", "50", "--rounds", "1", "--out", "{out}/render.json"],
    "cql": ["--variants", "reference,eager", "--repeats", "1", "--seconds", "0.2", "--batch",
            "32", "--gemm-size", "256", "--gemm-seconds", "0.1", "--out", "{out}/cql.json"],
    "cql-cpu": ["--variants", "eager", "--repeats", "1", "--seconds", "0.2", "--batch", "32",
                "--gemm-size", "256", "--gemm-seconds", "0.1", "--out", "{out}/cql-cpu.json"],
    "data-sharing": ["--profile", "smoke", "--data-profile", "smoke", "--steps", "1",
                     "--methods", "no-sharing,uds"],
    "acl": ["--profile", "smoke", "--data-profile", "smoke", "--steps", "1", "--methods", "acl"],
    "images": ["--variants", "cql-images,encoder-fwd-bwd", "--batch", "8", "--repeats", "1",
               "--seconds", "0.2", "--out", "{out}/images.json"],
    "example-based": ["--variants", "ceborl-small,cql-small", "--batch", "32", "--repeats", "1",
                      "--seconds", "0.2", "--out", "{out}/example_based.json"],
    "profile-default": ["--updates", "2", "--batch", "32", "--out", "{out}/profile-default.json"],
    "profile-keep": ["--updates", "2", "--batch", "32", "--out", "{out}/profile-keep.json"],
    "ant-reacher": ["--seconds", "2", "--only", "env,updates,ours",
                    "--out", "{out}/ant_reacher.json"],
}


def command(name: str, quick_out: Path | None = None) -> list[str]:
    """The argv (after the interpreter) of benchmark `name`; quick if `quick_out` is a folder."""
    argv = dict(BENCHES)[name]
    script, args = str(HERE / argv[0]), argv[1:]
    if quick_out is not None:
        # The quick run's own output arguments replace the full run's (argparse: the last wins).
        args = [*args, *(a.replace("{out}", str(quick_out)) for a in QUICK[name])]
    return [script, *args]


def main() -> int:
    args = sys.argv[1:]
    quick = "--quick" in args
    only = set(args) - {"--quick"}
    unknown = only - set(dict(BENCHES))
    if unknown:
        print(f"[bench] unknown: {', '.join(sorted(unknown))}; known: "
              f"{', '.join(n for n, _ in BENCHES)}", file=sys.stderr)
        return 2
    quick_out = HERE.parent / "runs" / "perf" / "quick" if quick else None
    failed = []
    for name, _ in BENCHES:
        if only and name not in only:
            continue
        print(f"\n[bench] {name}", flush=True)
        env = dict(os.environ, PYTHONPATH=str(HERE.parent))
        if subprocess.call([sys.executable, *command(name, quick_out)], env=env) != 0:
            failed.append(name)
    if failed:
        print(f"[bench] failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
