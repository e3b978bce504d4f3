"""The AntMaze suites ``antmaze-medium`` and ``antmaze-large``: the data-sharing paper's AntMaze.

Kept apart from the domain's code: `benchmark.provenance.generator_version` hashes every other
module of this folder, not this one, so choosing a profile's numbers does not change the bytes
its datasets regenerate to.

Data: ``antmaze/<maze>-v2`` (episodes truncated where the ant lands on its back; v1's rows were
41% a fallen ant, docs/diagnostics/antmaze.md).

Protocol numbers of the suites (`benchmark.protocol` has the rules every suite shares):
    ``paper``: data-sharing paper, Table 1 caption: 6 seeds, mean +- 95% CI. Its training
        length, checkpointing and episode count are not in the paper text, so we DECIDE 500k
        steps as for door/drawer, a checkpoint every 50k (an AntMaze evaluation is up to 1000
        steps per episode, 5x door/drawer's), the final checkpoint scored, 10 episodes per task.
        With the CQL AntMaze settings of baselines/configs/antmaze-*-paper.toml.
    ``cpu``: 70k steps, a checkpoint every 10k, the final 3 (50k-70k) scored, 10 episodes per
        task, 3 seeds (as door/drawer's cpu protocol), with baselines/configs/antmaze-*-cpu.toml:
        the length chosen by the pre-declared rule of docs/diagnostics/antmaze.md on four seed-0
        curves to 150k on medium-v2 (No Sharing, CUDS, UDS, CDS; only checkpoints after the CQL
        settings' 40k of behaviour cloning are candidates). The curves were flat near 0
        successes, so the rule found 70k stable; antmaze-large takes medium's length (its own
        curves not run).
    ``smoke``: 200 steps on the tiny datasets, one checkpoint, one episode per task, one seed:
        plumbing only, and cheap (an episode may last 1000 steps: the large maze's 7 tasks cost
        7,000 simulator steps per evaluation), since `make reproduce-tables` retrains it.
"""

from __future__ import annotations

from benchmark.envs.antmaze.maze import Maze
from benchmark.suite import Settings, Suite

_DATA_SHARING = "data-sharing paper, Table 1 caption (6 seeds, 95% CI); the rest decided (module)"


def suite(maze: Maze) -> Suite:
    """The suite ``antmaze-<maze>`` of one maze."""
    name = f"antmaze-{maze.name}"
    return Suite(
        name=name, domain=name, multitask=True, dataset_id=f"antmaze/{maze.name}-v2",
        success_examples_id=None,
        profiles={
            "paper": Settings(
                images=False, train_steps=500_000, checkpoint_every=50_000, scored_checkpoints=1,
                eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING),
            "cpu": Settings(
                images=False, train_steps=70_000, checkpoint_every=10_000, scored_checkpoints=3,
                eval_episodes=10, seeds=(0, 1, 2),
                source=_DATA_SHARING + "; steps reduced (cpu), length from curves (module)"),
            "smoke": Settings(
                images=False, train_steps=200, checkpoint_every=200, scored_checkpoints=1,
                eval_episodes=1, seeds=(0,), dataset_id=f"antmaze/{maze.name}-tiny-v1",
                source="smoke (plumbing only)"),
        },
    )
