"""The package picks MuJoCo's offscreen backend itself (issue 48): no opaque FatalError headless."""

import os
import subprocess
import sys

import pytest

from benchmark import gl


def test_a_users_choice_and_a_display_are_left_alone():
    env = {"MUJOCO_GL": "osmesa"}
    assert gl.choose_backend(env, lambda lib: True) == "osmesa" and env == {"MUJOCO_GL": "osmesa"}
    env = {"DISPLAY": ":0"}
    assert gl.choose_backend(env, lambda lib: True) is None and "MUJOCO_GL" not in env


def test_headless_takes_egl_then_osmesa_then_says_nothing_was_found():
    env: dict[str, str] = {}
    assert gl.choose_backend(env, lambda lib: True) == "egl"
    assert env == {"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl"}
    env = {}
    assert gl.choose_backend(env, lambda lib: "OSMesa" in lib) == "osmesa"
    assert env["MUJOCO_GL"] == "osmesa"
    env = {}
    with pytest.warns(RuntimeWarning, match="libegl1 libegl-mesa0 libgl1-mesa-dri"):
        assert gl.choose_backend(env, lambda lib: False) is None
    assert env == {}


def test_the_multimodal_env_renders_without_mujoco_gl_set(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    code = ("import gymnasium as gym, os, benchmark.envs\n"
            "e = gym.make('Rewardless/MultimodalMetaWorld-v1', images=True)\n"
            "obs, _ = e.reset(seed=0)\n"
            "print(os.environ['MUJOCO_GL'], obs['image'].shape, int(obs['image'].std() > 0))\n")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=180, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    backend, *shape, textured = done.stdout.split()
    assert backend in ("egl", "osmesa") and textured == "1"
