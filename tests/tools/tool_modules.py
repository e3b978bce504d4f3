"""Import a checkout-only script of tools/ as a module for the time of a test module."""

import importlib.util
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

TOOLS = Path(__file__).resolve().parents[2] / "tools"


@contextmanager
def tool_module(name: str) -> Iterator[ModuleType]:
    """``tools/<name>.py`` imported under `name` (registered while in use, for dataclasses)."""
    spec = importlib.util.spec_from_file_location(name, TOOLS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop(name, None)
