"""The multimodal suite: ``multimodal``, Table 1 of the example-based paper.

Kept apart from the domain's code: `benchmark.provenance.generator_version` hashes every other
module of this folder, not this one, so choosing a profile's numbers does not change the bytes
its datasets regenerate to.

Protocol numbers of the suite (`benchmark.protocol` has the rules every suite shares):
    ``paper``: example-based paper, Sec. 5 and Table 1 caption: 500k gradient steps, a checkpoint
        every 5k, score = success over the final 5 checkpoints x 3 seeds x 10 episodes.
    ``cpu``: state observations, 50k steps, checkpoint every 1k, the final 5 scored as the paper
        does (46k-50k); 5 methods x 5 tasks x 3 seeds = 75 results, 63 trainings (BC trains once
        per seed). Networks and sample counts shrunk in baselines/configs/multimodal-cpu.toml
        (measured there). The length was chosen from learning curves (seed 0, to 60k, every 1k)
        by a rule fixed before they were all in (experiments/diagnostics/choose_length.py --rule
        multimodal; docs/diagnostics/ceborl-multimodal.md): the shortest length whose final-5
        score stays within 15, else 20, points of the score at every later length, 10k of curve
        after it; else 50k, its deviation stated. Neither tolerance found one: CEBORL's
        lever-pull score swings, so 50k, where its final-5 score is 66% and 10% at 60k (a
        deviation of 56 points); the other five curves deviate by at most 10 after 50k
        (docs/diagnostics/data/length-choice-multimodal.json).
    ``smoke``: 200 steps on the tiny datasets; plumbing only.
"""

from __future__ import annotations

from benchmark.suite import Settings, Suite

_EXAMPLE_BASED = "example-based paper, Sec. 5 and Table 1 caption"

SUITE = Suite(
    name="multimodal", domain="multimodal", multitask=False,
    dataset_id="multimodal/replay-v1", success_examples_id="multimodal/success-examples-v1",
    profiles={
        "paper": Settings(
            images=True, train_steps=500_000, checkpoint_every=5_000, scored_checkpoints=5,
            eval_episodes=10, seeds=(0, 1, 2), source=_EXAMPLE_BASED),
        "cpu": Settings(
            images=False, train_steps=50_000, checkpoint_every=1_000, scored_checkpoints=5,
            eval_episodes=10, seeds=(0, 1, 2),
            source=_EXAMPLE_BASED + "; steps reduced (cpu profile)"),
        "smoke": Settings(
            images=False, train_steps=200, checkpoint_every=100, scored_checkpoints=1,
            eval_episodes=2, seeds=(0, 1), dataset_id="multimodal/replay-tiny-v1",
            success_examples_id="multimodal/success-examples-tiny-v1",
            source="smoke (plumbing only)"),
    },
)
