"""The command line answers fast: its import pulls in no heavy package a command may not need."""

import subprocess
import sys


def test_the_cli_imports_neither_torch_nor_mujoco_until_a_command_needs_them():
    code = ("import sys, benchmark.cli; "
            "print(sorted(m for m in ('torch', 'mujoco', 'metaworld', 'ray') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         check=True)
    assert out.stdout.strip() == "[]"
