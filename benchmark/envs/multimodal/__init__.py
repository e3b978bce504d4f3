"""Multimodal Meta-World: five tasks on one table, 64x64 images, the example-based paper's suite.

The env is `benchmark.envs.multimodal.env.MultimodalEnv`, the behaviour policies and roller that
generate its datasets are in ``policies.py``. The suite ``multimodal`` is Table 1 of the
example-based paper: one agent per task (observations carry no task id), success examples from a
separate dataset.

The suite and its protocol numbers are in ``suites.py``.
"""

from __future__ import annotations

from benchmark.envs import Domain, register
from benchmark.envs.multimodal.suites import SUITE

TASKS = ("dial-turn", "door-open", "drawer-open", "lever-pull", "plate-slide")
"""Task names in task-id order (the example-based paper's Table 1 columns)."""

AGENT_STEPS = 50
"""Agent steps per episode (then truncated)."""

DOMAIN = register(Domain(
    name="multimodal",
    tasks=TASKS,
    env_id="Rewardless/MultimodalMetaWorld-v1",
    env_entry_point="benchmark.envs.multimodal.env:MultimodalEnv",
    episode_steps=AGENT_STEPS,
    task_indicator=None,
    roller="benchmark.envs.multimodal.policies:Roller",
    images=True,
    suites=(SUITE,),
))
