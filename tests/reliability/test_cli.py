"""The command line: fast to start, plain about user errors, clear about where results went."""

import os
import subprocess
import sys
from pathlib import Path


def test_the_cli_imports_neither_torch_nor_mujoco_until_a_command_needs_them():
    code = ("import sys, benchmark.cli; "
            "print(sorted(m for m in ('torch', 'mujoco', 'metaworld', 'ray') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         check=True)
    assert out.stdout.strip() == "[]"


import pytest  # noqa: E402


@pytest.mark.parametrize("argv, says", [
    (["run", "--profile", "smoke", "--suite", "nope"], "unknown suite 'nope'; known: "),
    (["run", "--profile", "smok", "--suite", "toy"], "unknown profile 'smok'; did you mean"),
    (["run", "--profile", "smoke", "--suite", "tyo"], "unknown suite 'tyo'; did you mean 'toy'"),
    (["run", "--profile", "smoke", "--suite", "toy", "--methods", "bcc"],
     "unknown method 'bcc'; did you mean 'bc'?"),
    (["run", "--profile", "smoke", "--suite", "toy", "--seeds", "x"], "'x' is not an integer"),
    (["run", "--profile", "smoke", "--suite", "toy", "--seeds", "7"], "not seeds of the toy"),
    (["datasets", "info", "nope/x-v1"], "unknown dataset id 'nope/x-v1'"),
    (["run", "--bogus"], "No such option: --bogus"),
])
def test_a_user_error_is_a_plain_message_and_status_2(argv, says, tmp_path):
    out = subprocess.run([sys.executable, "-m", "benchmark.cli", *argv, "--results",
                          str(tmp_path)] if argv[0] == "run" and "--bogus" not in argv else
                         [sys.executable, "-m", "benchmark.cli", *argv],
                         capture_output=True, text=True, timeout=120)
    text = " ".join((out.stdout + out.stderr).split())
    assert out.returncode == 2, text
    assert says in text and "Traceback" not in text


def test_an_error_is_one_line_when_piped(tmp_path):
    out = subprocess.run([sys.executable, "-m", "benchmark.cli", "run", "--profile", "smoke",
                          "--suite", "nope-nope-nope-nope-nope-nope-nope-nope-nope-nope",
                          "--results", str(tmp_path)], capture_output=True, text=True,
                         timeout=120)
    (line,) = [ln for ln in (out.stdout + out.stderr).splitlines() if ln.startswith("error:")]
    assert "known: antmaze-large" in line and line.rstrip().endswith("toy-tasks")


def test_debug_shows_the_traceback():
    out = subprocess.run([sys.executable, "-m", "benchmark.cli", "--debug", "run", "--profile",
                          "smoke", "--suite", "nope"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1 and "Traceback" in out.stderr


def test_datasets_list_gives_whole_ids_to_a_pipe_and_json():
    from benchmark.data import available_ids

    base = [sys.executable, "-m", "benchmark.cli", "datasets", "list"]
    plain = subprocess.run(base, capture_output=True, text=True, timeout=120, check=True)
    header, *lines = plain.stdout.splitlines()
    assert header.split("\t") == ["id", "kind", "domain", "episodes", "transitions", "cached"]
    assert [line.split("\t")[0] for line in lines] == available_ids()
    js = subprocess.run([*base, "--json"], capture_output=True, text=True, timeout=120, check=True)
    import json

    assert [json.loads(line)["id"] for line in js.stdout.splitlines()] == available_ids()


def test_run_says_where_each_result_went_and_its_score_and_a_failure_is_status_1(tmp_path):
    here = str(Path(__file__).parents[1] / "runner")  # sleepy_method:broken cannot be built
    base = [sys.executable, "-m", "benchmark.cli", "run", "--profile", "smoke", "--suite", "toy",
            "--seeds", "0", "--results", str(tmp_path / "results")]
    env = {**os.environ, "PYTHONPATH": here, "REWARDLESS_RUNS": str(tmp_path / "runs")}
    ok = subprocess.run([*base, "--methods", "random"], capture_output=True, text=True,
                        timeout=300, env=env)
    assert ok.returncode == 0, ok.stderr
    assert "smoke/toy/random/seed0: left " in ok.stdout and "-> " + str(tmp_path) in ok.stdout
    bad = subprocess.run([*base, "--methods", "sleepy_method:broken,bc"], capture_output=True,
                         text=True, timeout=300, env=env)
    assert bad.returncode == 1
    assert "smoke/toy/bc/seed0: left" in bad.stdout  # the others still ran
    assert "this method cannot be built" in bad.stderr and "Traceback" not in bad.stderr


def test_progress_in_a_log_is_one_plain_line_per_file_and_per_run(tmp_path):
    env = {**os.environ, "REWARDLESS_DATA": str(tmp_path / "data"),
           "REWARDLESS_RUNS": str(tmp_path / "runs")}
    got = subprocess.run([sys.executable, "-m", "benchmark.cli", "datasets", "get",
                          "toy/reach-v1"], capture_output=True, text=True, timeout=120, env=env)
    assert got.returncode == 0, got.stderr
    lines = [x for x in got.stderr.splitlines() if "files (" in x]
    assert [x.split(": ")[1].split()[0] for x in lines] == ["1/4", "2/4", "3/4", "4/4"]
    assert "\r" not in got.stderr  # no redraws
    ran = subprocess.run([sys.executable, "-m", "benchmark.cli", "run", "--profile", "smoke",
                          "--suite", "toy", "--methods", "random", "--results",
                          str(tmp_path / "results")], capture_output=True, text=True,
                         timeout=300, env=env)
    assert ran.returncode == 0 and "runs: done 2" in ran.stderr


def test_help_starts_without_the_heavy_modules():
    """``rewardless --help`` loads no torch, numpy, pydantic models or domains (issue 45)."""
    code = ("import sys\n"
            "from benchmark.cli import app\n"
            "try:\n"
            "    app(['--help'], standalone_mode=False)\n"
            "except SystemExit:\n"
            "    pass\n"
            "heavy = ('torch', 'numpy', 'pydantic', 'gymnasium', 'mujoco', 'benchmark.envs',\n"
            "         'benchmark.regression', 'benchmark.results', 'benchmark.agent')\n"
            "print('loaded:', *(m for m in heavy if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True).stdout.strip().splitlines()
    assert out[-1] == "loaded:", f"--help imported {out[-1]}"


def test_results_check_names_each_problem_file_and_exits_1(tmp_path):
    from benchmark.runner import execute, plan

    (spec,) = plan("smoke", ["toy"], ["random"], seeds=[0])
    execute([spec], results_root=tmp_path, work_root=tmp_path / "w", show_progress=False,
            threads=1)
    base = [sys.executable, "-m", "benchmark.cli", "results", "check"]
    ok = subprocess.run([*base, str(tmp_path / "smoke")], capture_output=True, text=True,
                        timeout=120)
    assert ok.returncode == 0 and "1 current, 0 with problems" in ok.stderr
    bad = tmp_path / "smoke" / "toy" / "random" / "seed1.json"
    bad.write_text("{")
    out = subprocess.run([*base, str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1
    (line,) = out.stdout.splitlines()
    assert line.startswith(f"{bad}: ") and "not JSON" in line
    assert "2 result file(s), 1 current, 1 with problems" in out.stderr
