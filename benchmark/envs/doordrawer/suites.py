"""The door/drawer suite: ``doordrawer``, the data-sharing paper's Meta-World rows.

Kept apart from the domain's code: `benchmark.provenance.generator_version` hashes every other
module of this folder, not this one, so choosing a profile's numbers does not change the bytes
its datasets regenerate to.

Protocol numbers of the suite (`benchmark.protocol` has the rules every suite shares):
    ``paper``: data-sharing paper, Table 1 caption: 6 seeds, mean +- 95% CI; its training length,
        checkpointing and episode count are not in the paper text (Appendix B is not in our
        copy), so we DECIDE 500k steps, checkpoint every 5k, score the final checkpoint only, 10
        episodes per task - written here, not hidden in code.
    ``cpu``: 40k steps, checkpoint every 5k, the final 3 checkpoints scored (30k, 35k, 40k), 10
        episodes per task each, with the cpu method configs of baselines/configs/doordrawer-cpu.toml
        (issue 11). Why this length: on solved demo episodes the critic's early-step values are
        still far below their discounted return at 10k-20k updates and match it from ~30k on
        (No Sharing seed 0: drawer-open demos Q(0-49) -15.7 / +12.0 at 10k / 20k against a return
        of 38.3; docs/diagnostics/cql-doordrawer.md), so a shorter protocol scores policies whose
        values have not propagated (the earlier 15k protocol scored 0% on three of four tasks for
        every CQL method). Three checkpoints, not one: adjacent checkpoints of the 15k results
        swung 9/10 -> 4/10 and 0/10 -> 10/10 on one task. The 100k learning curves of the
        diagnostics (in progress) decide whether 40k is where the final scores are stable.
    ``smoke``: 200 steps on ``doordrawer/multitask-tiny-v1``; plumbing only.
"""

from __future__ import annotations

from benchmark.protocol import Settings, Suite

_DATA_SHARING = "data-sharing paper, Table 1 caption (6 seeds, 95% CI); the rest decided (module)"

SUITE = Suite(
    name="doordrawer", domain="doordrawer", multitask=True,
    dataset_id="doordrawer/multitask-v1", success_examples_id=None,
    profiles={
        "paper": Settings(
            images=False, train_steps=500_000, checkpoint_every=5_000, scored_checkpoints=1,
            eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING),
        "cpu": Settings(
            images=False, train_steps=40_000, checkpoint_every=5_000, scored_checkpoints=3,
            eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5),
            source=_DATA_SHARING + "; steps reduced (cpu)"),
        "smoke": Settings(
            images=False, train_steps=200, checkpoint_every=100, scored_checkpoints=1,
            eval_episodes=2, seeds=(0, 1), dataset_id="doordrawer/multitask-tiny-v1",
            source="smoke (plumbing only)"),
    },
)
