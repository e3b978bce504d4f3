"""The command line answers fast: its import pulls in no heavy package a command may not need."""

import subprocess
import sys


def test_the_cli_imports_neither_torch_nor_mujoco_until_a_command_needs_them():
    code = ("import sys, benchmark.cli; "
            "print(sorted(m for m in ('torch', 'mujoco', 'metaworld', 'ray') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         check=True)
    assert out.stdout.strip() == "[]"


import pytest  # noqa: E402


@pytest.mark.parametrize("argv, says", [
    (["run", "--profile", "smoke", "--suite", "nope"], "no protocol for suite='nope'"),
    (["run", "--profile", "smok", "--suite", "toy"], "profile='smok'"),
    (["run", "--profile", "smoke", "--suite", "toy", "--methods", "nope"], "no method 'nope'"),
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


def test_debug_shows_the_traceback():
    out = subprocess.run([sys.executable, "-m", "benchmark.cli", "--debug", "run", "--profile",
                          "smoke", "--suite", "nope"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1 and "Traceback" in out.stderr


def test_datasets_list_gives_whole_ids_to_a_pipe_and_json():
    from benchmark.data import available_ids

    base = [sys.executable, "-m", "benchmark.cli", "datasets", "list"]
    plain = subprocess.run(base, capture_output=True, text=True, timeout=120, check=True)
    assert [line.split("\t")[0] for line in plain.stdout.splitlines()] == available_ids()
    js = subprocess.run([*base, "--json"], capture_output=True, text=True, timeout=120, check=True)
    import json

    assert [json.loads(line)["id"] for line in js.stdout.splitlines()] == available_ids()
