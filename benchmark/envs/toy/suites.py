"""The toy suites: ``toy`` (the regression check's) and ``toy-tasks``, never in a table.

Kept apart from the domain's code: `benchmark.provenance.generator_version` hashes every other
module of this folder, not this one, so choosing a profile's numbers does not change the bytes
its datasets regenerate to.

Suite ``toy``: two tasks, one task-conditioned agent per seed, never in a table. Profiles:
    ``smoke``: 40 steps, 3 evaluation episodes; for tests and an outside method's first end-to-end
        check (plumbing only).
    ``ci``: the regression check of the reference baselines (`benchmark.regression`), with the
        small configs of baselines/configs/toy-ci.toml. 1000 updates, checkpoints every 200, the
        final two scored, 10 episodes each (20 per task score). Measured on the 2-core Skylake-SP
        machine with those configs: No Sharing's two tasks were at 0.0-0.7 success after 400
        updates (seeds 0-2) and at 1.0 from 800 on (seeds 3-5); Sharing All, UDS, CDS, CUDS,
        Reward Predictor and VICE (seeds 0-1) and RCE (seeds 0-3) at 0.8-1.0 by 800 and 1.0 at
        1000, ORIL and d-CQL (seed 0) too; random at 0.0-0.2; so 1000 with the last two scored
        gives a score that a broken learner does not reach. Not yet CEBORL and the
        example-based RCE (seed 0: 1.0 / 0.0 and 0.0 / 0.0; their ci config is still open).
        Five seeds: the bands are made from all five (``rewardless regression update``;
        leaderboard/regression/bands.json), the check runs the first two.

Suite ``toy-tasks``: the same tasks and data as a per-task suite (one agent per task, as
multimodal Meta-World), ``smoke`` only: the per-task paths of the runner in seconds (e.g. one
training of a task-agnostic method serving every task). Never in a table.
"""

from __future__ import annotations

from benchmark.suite import Settings, Suite

SUITE = Suite(
    name="toy", domain="toy", multitask=True, dataset_id="toy/reach-v1",
    success_examples_id=None, in_tables=False,
    profiles={
        "smoke": Settings(
            images=False, train_steps=40, checkpoint_every=10, scored_checkpoints=2,
            eval_episodes=3, seeds=(0, 1), source="toy suite (plumbing only)"),
        "ci": Settings(
            images=False, train_steps=1000, checkpoint_every=200, scored_checkpoints=2,
            eval_episodes=10, seeds=(0, 1, 2, 3, 4),
            source="toy suite, regression check of the baselines (module docstring)"),
    },
)

PER_TASK_SUITE = Suite(
    name="toy-tasks", domain="toy", multitask=False, dataset_id="toy/reach-v1",
    success_examples_id=None, in_tables=False,
    profiles={"smoke": Settings(
        images=False, train_steps=40, checkpoint_every=10, scored_checkpoints=2,
        eval_episodes=3, seeds=(0, 1), source="toy suite, per task (plumbing only)")},
)
