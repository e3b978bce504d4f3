"""Learning curves: success rate per checkpoint, mean over seeds with a 95% t-interval band."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from benchmark import protocol as protocol_mod
from benchmark import stats
from benchmark.files import atomic_file
from benchmark.tables.scores import Collection


def plot_suite(coll: Collection, suite: str, path: Path) -> Path:
    """One panel per task, one line per method; scored checkpoints shaded. Writes a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = protocol_mod.get(suite, coll.profile)
    fig, axes = plt.subplots(1, len(p.tasks), figsize=(3.2 * len(p.tasks), 2.8), squeeze=False)
    for ax, task in zip(axes[0], p.tasks, strict=True):
        for s, method in sorted(coll.runs):
            if s != suite:
                continue
            curves = defaultdict(list)  # seeds with the same checkpoints are averaged together
            for points in coll.curves(suite, method, task).values():
                steps, rate = zip(*points, strict=True)
                curves[steps].append(rate)
            for steps, rates in curves.items():
                x, y = np.asarray(steps), np.asarray(rates)
                mean = y.mean(axis=0)
                ax.plot(x, mean, label=method)
                if len(y) > 1:
                    half = np.array([stats.mean_ci(y[:, i]).half_width for i in range(y.shape[1])])
                    ax.fill_between(x, np.clip(mean - half, 0, 1), np.clip(mean + half, 0, 1),
                                    alpha=0.2)
        ax.axvspan(p.scored_steps[0] - p.checkpoint_every / 2, p.train_steps, color="0.9", zorder=0)
        ax.set_title(task)
        ax.set_xlabel("gradient steps")
        ax.set_ylim(-0.05, 1.05)
    axes[0][0].set_ylabel("success rate")
    axes[0][-1].legend(fontsize="small")
    fig.suptitle(f"{suite} ({coll.profile}); shaded: scored checkpoints", fontsize="small")
    fig.tight_layout()
    with atomic_file(path) as f:  # the whole PNG or none
        fig.savefig(f, dpi=100, format="png")
    plt.close(fig)
    return path
