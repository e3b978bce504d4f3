"""Meta-World door/drawer: one Sawyer scene, four tasks, the data-sharing paper's Meta-World suite.

The env is `benchmark.envs.doordrawer.env.DoorDrawerEnv` (scene, tasks, observation layout), the
behaviour policies and roller that generate its datasets are in ``policies.py``. The suite
``doordrawer`` is the data-sharing paper's Meta-World rows (Table 1 and 3), one task-conditioned
agent per seed.

Protocol numbers of the suite (`benchmark.protocol` has the rules every suite shares):
    ``paper``: data-sharing paper, Table 1 caption: 6 seeds, mean +- 95% CI; its training length,
        checkpointing and episode count are not in the paper text (Appendix B is not in our
        copy), so we DECIDE 500k steps, checkpoint every 5k, score the final checkpoint only, 10
        episodes per task - written here, not hidden in code.
    ``cpu``: 15k steps, checkpoint every 5k; with the cpu method configs of
        baselines/configs/doordrawer-cpu.toml a CQL-family update runs ~30/s on one thread (RCE
        ~13/s), so a run costs ~9 min (RCE ~20) and 8 methods x 3 seeds ~2 h on 2 workers. (10k
        steps was measured too short: CUDS's Q-values were still recovering from their early
        conservative dip and 3 of 4 tasks were at 0% at 10k, issue 5 note.)
    ``smoke``: 200 steps on ``doordrawer/multitask-tiny-v1``; plumbing only.
"""

from __future__ import annotations

from benchmark.envs import Domain, TaskIndicator, register
from benchmark.protocol import Settings, Suite

TASKS = ("door-open", "door-close", "drawer-open", "drawer-close")
"""Task names in task-id order (the one-hot at the end of the observation)."""

EPISODE_STEPS = 200
"""Agent steps per episode (then truncated)."""

_DATA_SHARING = "data-sharing paper, Table 1 caption (6 seeds, 95% CI); the rest decided (module)"

SUITE = Suite(
    name="doordrawer", domain="doordrawer", multitask=True,
    dataset_id="doordrawer/multitask-v1", success_examples_id=None,
    profiles={
        "paper": Settings(
            images=False, train_steps=500_000, checkpoint_every=5_000, scored_checkpoints=1,
            eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING),
        "cpu": Settings(
            images=False, train_steps=15_000, checkpoint_every=5_000, scored_checkpoints=1,
            eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5),
            source=_DATA_SHARING + "; steps reduced (cpu)"),
        "smoke": Settings(
            images=False, train_steps=200, checkpoint_every=100, scored_checkpoints=1,
            eval_episodes=2, seeds=(0, 1), dataset_id="doordrawer/multitask-tiny-v1",
            source="smoke (plumbing only)"),
    },
)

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
