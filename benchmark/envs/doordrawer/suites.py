"""The door/drawer suite: ``doordrawer``, the data-sharing paper's Meta-World rows.

Kept apart from the domain's code: `benchmark.provenance.generator_version` hashes every other
module of this folder, not this one, so choosing a profile's numbers does not change the bytes
its datasets regenerate to.

Protocol numbers of the suite (`benchmark.protocol` has the rules every suite shares):
    ``paper``: data-sharing paper, Table 1 caption: 6 seeds, mean +- 95% CI; its training length,
        checkpointing and episode count are not in the paper text (Appendix B is not in our
        copy), so we DECIDE 500k steps, checkpoint every 5k, score the final checkpoint only, 10
        episodes per task - written here, not hidden in code.
    ``cpu``: 80k steps, checkpoint every 5k, the final 5 checkpoints scored (60k-80k), 10
        episodes per task each, seeds 0-2, with the cpu method configs of
        baselines/configs/doordrawer-cpu.toml (issue 11). The length was chosen from learning
        curves to 100k of No Sharing, UDS, CUDS (the cpu configs) and BC, two seeds each, by a
        rule fixed before the second seed's curves were in (experiments/diagnostics/choose_length.py
        --rule; docs/diagnostics/cql-doordrawer.md): the shortest length whose final-k score
        stays within a tolerance of the score at every later length up to 20k beyond it, for
        every method and task, trying (final 3, 15 points), (final 5, 15), (final 5, 20) in
        that order. The first two found no stable length up to 80k (at 80k the largest
        deviation was 21.7 and 16 points); the third chose 80k (largest deviation 16 points,
        CUDS). Five checkpoints, not three: the scores swing between adjacent checkpoints as
        values collapse and recover (No Sharing seed 0's door-close: 0/10 at 35k-50k, 6-9/10
        from 55k), and five give 50 episodes per task and seed (the example-based paper scores
        its final 5 too). Three seeds, not the paper's six: a run costs ~2.2 h of one core here
        (~10 updates/s in float32), 8 CQL-family methods x 3 seeds ~55 core-hours. The earlier
        40k protocol (final 3) is no longer stable by this measure: 26-54 points.
    ``smoke``: 200 steps on ``doordrawer/multitask-tiny-v1``; plumbing only.
"""

from __future__ import annotations

from benchmark.suite import Settings, Suite

_DATA_SHARING = "data-sharing paper, Table 1 caption (6 seeds, 95% CI); the rest decided (module)"

SUITE = Suite(
    name="doordrawer", domain="doordrawer", multitask=True,
    dataset_id="doordrawer/multitask-v1", success_examples_id=None,
    profiles={
        "paper": Settings(
            images=False, train_steps=500_000, checkpoint_every=5_000, scored_checkpoints=1,
            eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING),
        "cpu": Settings(
            images=False, train_steps=80_000, checkpoint_every=5_000, scored_checkpoints=5,
            eval_episodes=10, seeds=(0, 1, 2),
            source=_DATA_SHARING + "; steps and seeds reduced (cpu), length from curves "
                   "(module)"),
        "smoke": Settings(
            images=False, train_steps=200, checkpoint_every=100, scored_checkpoints=1,
            eval_episodes=2, seeds=(0, 1), dataset_id="doordrawer/multitask-tiny-v1",
            source="smoke (plumbing only)"),
    },
)
