"""Which OpenGL backend MuJoCo renders offscreen with, chosen before MuJoCo is imported.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported: ``glfw`` (its default)
needs a display, and on a headless machine (a server, CI, a container) rendering then fails with
an opaque ``FatalError``. `choose_backend` runs when `benchmark.envs` is imported, before any
domain imports MuJoCo: a ``MUJOCO_GL`` the user set is kept; with a display, MuJoCo's default is
kept; otherwise ``egl`` if libEGL loads, else ``osmesa`` if libOSMesa loads (software rendering,
slower: perf/bench_render.py measures both), else nothing is set and a warning says what to
install (`RENDERING_HELP`). A program that imports ``mujoco`` itself before ``benchmark`` must
set ``MUJOCO_GL`` itself: the choice cannot be changed after the import.
"""

from __future__ import annotations

import ctypes
import os
import warnings
from collections.abc import Callable, MutableMapping

#: Backends in the order tried, each with the shared libraries that make it work.
BACKENDS = (("egl", ("libEGL.so.1", "libEGL.so")),
            ("osmesa", ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")))

#: What a headless machine without EGL or OSMesa is told to do.
RENDERING_HELP = ("offscreen rendering needs EGL or OSMesa: on Debian/Ubuntu install "
                  "libegl1 libegl-mesa0 libgl1-mesa-dri (EGL) or libosmesa6 (OSMesa), or set "
                  "MUJOCO_GL to a backend that works here before importing benchmark or mujoco")


def _loadable(name: str) -> bool:
    try:
        ctypes.CDLL(name)
    except OSError:
        return False
    return True


def choose_backend(environ: MutableMapping[str, str] = os.environ,
                   loadable: Callable[[str], bool] = _loadable) -> str | None:
    """Set ``MUJOCO_GL`` in `environ` if unset and headless; return the backend in effect.

    None: MuJoCo's own default (a display is there, or no offscreen library was found).
    """
    if environ.get("MUJOCO_GL"):
        return environ["MUJOCO_GL"]
    if environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"):
        return None
    for backend, libraries in BACKENDS:
        if any(loadable(lib) for lib in libraries):
            environ["MUJOCO_GL"] = backend
            environ.setdefault("PYOPENGL_PLATFORM", backend)
            return backend
    warnings.warn(f"no display and no offscreen OpenGL library: image observations and "
                  f"renders will fail; {RENDERING_HELP}", RuntimeWarning, stacklevel=2)
    return None

