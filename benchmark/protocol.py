"""The evaluation protocol of every suite, as frozen data.

A `Protocol` says everything a score depends on that is not the method: the tasks, the dataset,
how long to train, when to checkpoint, which checkpoints are scored, how many evaluation episodes
each scored checkpoint gets, the fixed evaluation reset seeds, the success metric, the training
seeds and the aggregate. `get(suite, profile)` is the only way the runner, `evaluate()` and the
tables learn it, so a protocol cannot drift between them.

A suite is declared where its domain is (``benchmark/envs/<domain>/suites.py``, a `Suite` with
one `Settings` per profile, each number there with its source, records of `benchmark.suite`);
this module looks them up and holds the rules every suite shares. Profiles:
    ``paper``: the papers' settings (where a paper is silent, the decision is written beside the
        number, never hidden in code).
    ``cpu``: state observations and reduced steps, sized so one whole table finishes on a 2-core
        machine in hours. The protocol keeps the papers' seed counts; a sweep may run fewer and the
        tables say how many.
    ``smoke``: CI plumbing; a few hundred steps, 2 seeds, 2 episodes, the tiny datasets. Its numbers
        mean nothing and are never compared with a paper.
    ``ci``: the regression check's size (`benchmark.regression`): the toy suite only, a thousand
        updates with small networks, minutes for every reference baseline on 2 cores. Its numbers
        say only "the learners still learn"; no paper suite has it, so it never reaches a table.

Scoring is always by position (the final `scored_checkpoints` checkpoints), never by picking the
best checkpoint. The success metric is `ANY_STEP`: an episode counts as a success when
``info["success"]`` is true at any step of it (the data-sharing paper's Meta-World success is
per-episode success; the example-based paper counts "episodes in which the task is solved").
An action that is not a finite array of the action space's shape ends its episode as a failure; a
finite action outside the action box is clipped to it (`benchmark.evaluate.checked_action`).
"""

from __future__ import annotations

import dataclasses

from benchmark.errors import unknown

# The records live in the leaf module `benchmark.suite` (domains import them from there); they
# are this module's public names too, since every caller asks `benchmark.protocol` for them.
from benchmark.suite import (  # noqa: F401
    ANY_STEP,
    EVAL_SEED_BASE,
    INTERVAL_METHOD,
    PROFILES,
    Protocol,
    Settings,
    Suite,
    protocol_hash,
)


def suites() -> dict[str, Suite]:
    """Every registered suite, by name (from the registered domains)."""
    from benchmark import envs  # downward; here, not at the top, so `--help` needs no gymnasium

    return {s.name: s for d in envs.domains() for s in d.suites}


def get(suite: str, profile: str) -> Protocol:
    """The frozen protocol of `suite` at `profile`.

    Raises:
        KeyError: Unknown suite or profile: the closest known one, else the known ones.
    """
    from benchmark import envs

    known = suites()
    if suite not in known:
        raise KeyError(unknown("suite", suite, known))
    if profile not in known[suite].profiles:
        why = unknown("profile", profile, known[suite].profiles)
        if profile in PROFILES:  # a profile, but not one this suite has
            why = f"suite {suite!r} has no profile {profile!r}; its profiles: " + ", ".join(
                known[suite].profiles)
        raise KeyError(why)
    s = known[suite]
    domain = envs.get(s.domain)
    settings = dataclasses.asdict(s.profiles[profile])
    return Protocol(
        suite=suite, profile=profile, domain=domain.name, env_id=domain.env_id,
        tasks=domain.tasks, multitask=s.multitask,
        dataset_id=settings.pop("dataset_id") or s.dataset_id,
        success_examples_id=settings.pop("success_examples_id") or s.success_examples_id,
        **settings,
    )


