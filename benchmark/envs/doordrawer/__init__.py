"""Meta-World door/drawer: one Sawyer scene, four tasks, the data-sharing paper's Meta-World suite.

The env is `benchmark.envs.doordrawer.env.DoorDrawerEnv` (scene, tasks, observation layout), the
behaviour policies and roller that generate its datasets are in ``policies.py``. The suite
``doordrawer`` is the data-sharing paper's Meta-World rows (Table 1 and 3), one task-conditioned
agent per seed.

The suite and its protocol numbers are in ``suites.py``.
"""

from __future__ import annotations

from benchmark.envs import Domain, TaskIndicator, register
from benchmark.envs.doordrawer.suites import SUITE

TASKS = ("door-open", "door-close", "drawer-open", "drawer-close")
"""Task names in task-id order (the one-hot at the end of the observation)."""

EPISODE_STEPS = 200
"""Agent steps per episode (then truncated)."""

DOMAIN = register(Domain(
    name="doordrawer",
    tasks=TASKS,
    env_id="Rewardless/DoorDrawer-v1",
    env_entry_point="benchmark.envs.doordrawer.env:DoorDrawerEnv",
    episode_steps=EPISODE_STEPS,
    # 39-d Meta-World state (two frames of 18, the hidden goal's 3), then the one-hot task id.
    task_indicator=TaskIndicator(offset=39, num_tasks=len(TASKS)),
    roller="benchmark.envs.doordrawer.policies:Roller",
    images=True,
    suites=(SUITE,),
))
