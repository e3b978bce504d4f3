"""The papers' qualitative findings as data, checked against our results with their uncertainty.

A table cell says how one method scored; a finding says how two methods compare ("UDS outperforms
No Sharing"). Each `Finding` names two methods of one suite and a relation; `compare` turns the
per-seed average success of both into a difference of means with a Welch 95% t-interval, and
rliable's probability of improvement over the (seeds x tasks) scores. A finding may name a subset
of the suite's tasks (`Finding.tasks`: "on every task" is one finding per task), and its right-hand
side may be a level instead of a method (`Finding.level`: "near zero" is ``at_most`` 10%, the
interval of a - level). Every interval is `benchmark.stats.INTERVAL_METHOD` (seeds, then
episodes), so it lies within what the difference can be. The verdict is read off the interval,
never off the point estimate alone:

    greater   (a > b):   holds if low > 0; reversed if high < 0; else inconclusive
    at_least  (a >= b):  holds if low > 0; contradicted if high < 0; else consistent
    at_most   (a <= b):  holds if high < 0; contradicted if low > 0; else consistent
                         ("consistent": the interval includes 0, so a tie cannot be ruled out)
    close     (a ~ b):   holds if [low, high] lies in [-margin, margin]; contradicted if it lies
                         wholly outside; else inconclusive

A comparison of two methods that both scored 0% (or both 100%) on every seed and task says
nothing about either: "CUDS comes close to CDS" would hold, "UDS outperforms No Sharing" would
merely be inconclusive, when neither method ever succeeds. `compare` reads such a pair as
"untestable" (floor or ceiling), whatever the relation, once each has the two seeds an interval
needs.

The paper's own averages are shown beside ours (difference of the published means), so a claim
the published numbers themselves do not bear out is visible too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmark import stats

RELATIONS = {"greater": ">", "at_least": ">=", "at_most": "<=", "close": "~"}


@dataclass(frozen=True)
class Finding:
    """One comparison a paper makes.

    Attributes:
        claim: The claim in a few words.
        source: Where the paper makes it.
        suite: Suite whose results test it.
        a: Method key (registry name) on the left of `relation`.
        b: Method key on the right; empty when the right side is `level`.
        relation: One of `RELATIONS`.
        paper_table: Section of ``paper_values.toml`` holding both methods' `paper_column`.
        margin: For ``close``: the largest difference (percentage points) still called close.
        paper_column: The published column averaged over tasks (``average``; the example-based
            Table 1 calls it ``all``).
        paper_percent: Factor from the published unit to percent (1: percent, 100: fractions).
        tasks: The tasks compared (each seed's average over them); empty: every task of the suite,
            and the published `paper_column`. With tasks, the published value is the mean of the
            published task columns.
        level: A success level in percent to compare `a` against, instead of method `b`.
    """

    claim: str
    source: str
    suite: str
    a: str
    b: str
    relation: str
    paper_table: str
    margin: float = 10.0
    paper_column: str = "average"
    paper_percent: float = 1.0
    tasks: tuple[str, ...] = ()
    level: float | None = None

    def __post_init__(self) -> None:
        if self.relation not in RELATIONS:
            raise ValueError(f"unknown relation {self.relation!r}; expected {sorted(RELATIONS)}")
        if (self.level is None) == (not self.b):
            raise ValueError(f"finding {self.claim!r}: name either a method b or a level, not "
                             f"{'both' if self.b else 'neither'}")

    @property
    def right(self) -> str:
        """The right-hand side as shown: method b, or the level."""
        return self.b or f"{self.level:g}%"


_EB1 = "example-based paper, Sec. 5.1, Table 1 (multimodal Meta-World)"
_DS1 = "data-sharing paper, Sec. 5, Table 1 (Meta-World)"
_DS3 = "data-sharing paper, Sec. 5, Table 3 (Meta-World)"
_DS4 = "data-sharing paper, Sec. 5, Table 4 (Meta-World)"


def _antmaze(maze: str) -> tuple[Finding, ...]:
    """Table 1's and Table 3's claims on one AntMaze suite (the averaged row ``antmaze-<maze>``).

    The Table 1 caption ("Both CUDS and UDS outperforms ... No Sharing and reward learning
    methods") and Sec. 5's Question (2) (CUDS improves upon UDS) cover the AntMaze rows as the
    Meta-World ones; Table 3 compares both with CDS there too.
    """
    suite = f"antmaze-{maze}"
    t1 = f"data-sharing paper, Sec. 5, Table 1 (AntMaze {maze})"
    t3 = f"data-sharing paper, Sec. 5, Table 3 (AntMaze {maze})"

    def f(claim: str, source: str, a: str, b: str, relation: str, table: str) -> Finding:
        return Finding(f"{claim} on AntMaze {maze}", source, suite, a, b, relation, table,
                       paper_column=suite)

    return (
        f("UDS outperforms No Sharing", t1, "uds", "no-sharing", "greater", "ds_table1"),
        f("CUDS outperforms No Sharing", t1, "cuds", "no-sharing", "greater", "ds_table1"),
        f("CUDS at least matches UDS", t1, "cuds", "uds", "at_least", "ds_table1"),
        f("CUDS comes close to the CDS oracle (within 10 points)", t3, "cuds", "cds", "close",
          "ds_table3"),
        f("Reward Predictor at or below No Sharing", t1, "reward-predictor", "no-sharing",
          "at_most", "ds_table1"),
        f("VICE at or below No Sharing", t1, "vice", "no-sharing", "at_most", "ds_table1"),
        f("RCE at or below No Sharing", t1, "rce", "no-sharing", "at_most", "ds_table1"),
    )


def _eb(claim: str, b: str = "", *, a: str = "ceborl", relation: str = "greater",
        tasks: tuple[str, ...] = (), level: float | None = None) -> Finding:
    """A claim of the example-based paper's Table 1 (published in fractions, "all")."""
    return Finding(claim, _EB1, "multimodal", a, b, relation, "eb_table1", paper_column="all",
                   paper_percent=100.0, tasks=tasks, level=level)


#: Tasks of the example-based paper's multimodal Table 1, and of the data-sharing paper's
#: door/drawer ones where only a few demonstrations carry the task's label ("limited-demo": the
#: paper's central claim is that sharing helps there).
_MULTIMODAL = ("dial-turn", "door-open", "drawer-open", "lever-pull", "plate-slide")
_LIMITED_DEMO = ("door-close", "drawer-open")
#: "Near zero" and "strong", the words of the example-based paper's Sec. 5.1, as levels we DECIDE
#: (percent success): the paper gives no number.
NEAR_ZERO, STRONG = 10.0, 50.0

#: The papers' findings: the example-based paper's Table 1 ("CEBORL ... outperforms all the
#: baselines", Sec. 5.1, and its per-task remarks: CEBORL above RCE on every task; ORIL and BC
#: near zero except ORIL on plate-slide; d-CQL strong on lever-pull and plate-slide only) and the
#: data-sharing paper's Meta-World ones (the door/drawer issue; Table 4: UDS and CUDS above ACL,
#: which "cannot solve door-open or door-close", Sec. 5), and its AntMaze ones (`_antmaze`).
FINDINGS: tuple[Finding, ...] = (
    _eb("CEBORL outperforms RCE (no conservative term)", "rce-examples"),
    _eb("CEBORL outperforms ORIL (learned reward + CQL)", "oril"),
    _eb("CEBORL outperforms d-CQL (goal distance + CQL)", "d-cql"),
    _eb("CEBORL outperforms BC", "bc"),
    *(_eb(f"CEBORL outperforms RCE on {t}", "rce-examples", tasks=(t,)) for t in _MULTIMODAL),
    _eb("ORIL near zero except on plate-slide", a="oril", relation="at_most",
        tasks=tuple(t for t in _MULTIMODAL if t != "plate-slide"), level=NEAR_ZERO),
    _eb("ORIL above near zero on plate-slide", a="oril", tasks=("plate-slide",),
        level=NEAR_ZERO),
    _eb("BC near zero", a="bc", relation="at_most", tasks=_MULTIMODAL, level=NEAR_ZERO),
    _eb("d-CQL strong on lever-pull and plate-slide", a="d-cql", relation="at_least",
        tasks=("lever-pull", "plate-slide"), level=STRONG),
    _eb("d-CQL near zero on the other tasks", a="d-cql", relation="at_most",
        tasks=("dial-turn", "door-open", "drawer-open"), level=NEAR_ZERO),
    Finding("UDS outperforms No Sharing", _DS1, "doordrawer", "uds", "no-sharing", "greater",
            "ds_table1"),
    Finding("UDS outperforms No Sharing on the limited-demo tasks", _DS1, "doordrawer", "uds",
            "no-sharing", "greater", "ds_table1", tasks=_LIMITED_DEMO),
    Finding("CUDS outperforms No Sharing on the limited-demo tasks", _DS1, "doordrawer", "cuds",
            "no-sharing", "greater", "ds_table1", tasks=_LIMITED_DEMO),
    Finding("CUDS at least matches UDS", _DS1, "doordrawer", "cuds", "uds", "at_least",
            "ds_table1"),
    Finding("CUDS comes close to the CDS oracle (within 10 points)", _DS3, "doordrawer", "cuds",
            "cds", "close", "ds_table3"),
    Finding("Reward Predictor at or below No Sharing", _DS1, "doordrawer", "reward-predictor",
            "no-sharing", "at_most", "ds_table1"),
    Finding("VICE at or below No Sharing", _DS1, "doordrawer", "vice", "no-sharing", "at_most",
            "ds_table1"),
    Finding("RCE at or below No Sharing", _DS1, "doordrawer", "rce", "no-sharing", "at_most",
            "ds_table1"),
    Finding("UDS outperforms ACL (representation learning instead of sharing)", _DS4,
            "doordrawer", "uds", "acl", "greater", "ds_table4"),
    Finding("CUDS outperforms ACL", _DS4, "doordrawer", "cuds", "acl", "greater", "ds_table4"),
    Finding("ACL near zero on door-open and door-close", _DS4, "doordrawer", "acl", "",
            "at_most", "ds_table4", tasks=("door-open", "door-close"), level=NEAR_ZERO),
    *_antmaze("medium"),
    *_antmaze("large"),
)


@dataclass(frozen=True)
class Comparison:
    """Our evidence on one finding.

    Attributes:
        mean_a: Method a's average success over seeds and tasks, in percent.
        mean_b: Method b's, in percent.
        diff: mean_a - mean_b (per-seed averages), in percentage points.
        low: Lower end of its 95% interval (`benchmark.stats.difference`).
        high: Upper end.
        p_improvement: rliable P(a > b) with its bootstrap interval.
        seeds: (seeds of a, seeds of b).
        verdict: See the module docstring.
    """

    mean_a: float
    mean_b: float
    diff: float
    low: float
    high: float
    p_improvement: stats.Interval
    seeds: tuple[int, int]
    verdict: str

    @property
    def seeds_text(self) -> str:
        """``"a / b"`` seed counts; ``"-"`` for b when the right side is a level."""
        return f"{self.seeds[0]} / {self.seeds[1] or '-'}"


def verdict(relation: str, low: float, high: float, margin: float = 10.0) -> str:
    """The verdict on a claim given the 95% interval [low, high] of a - b (see module docs)."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return "inconclusive (too few seeds for an interval)"
    if relation == "greater":
        return "holds" if low > 0 else "reversed" if high < 0 else "inconclusive"
    tie = "consistent (interval includes 0)"
    if relation == "at_least":
        return "holds" if low > 0 else "contradicted" if high < 0 else tie
    if relation == "at_most":
        return "holds" if high < 0 else "contradicted" if low > 0 else tie
    if relation == "close":
        if -margin <= low and high <= margin:
            return "holds"
        return "contradicted" if high < -margin or low > margin else "inconclusive"
    raise ValueError(f"unknown relation {relation!r}")


def compare(a: stats.Counts, b: stats.Counts, relation: str,
            margin: float = 10.0) -> Comparison:
    """Compare two methods from their scored (seeds, tasks) outcomes.

    Args:
        a: Outcomes of method a, one row per seed.
        b: Outcomes of method b, same task columns.
        relation: One of `RELATIONS`.
        margin: For ``close``, in percentage points.
    """
    d = stats.difference(a, b)
    low, high = 100 * d.low, 100 * d.high
    poi = stats.probability_of_improvement(a.rates, b.rates, reps=1000)
    said = verdict(relation, low, high, margin)
    for level, name in ((0.0, "floor"), (1.0, "ceiling")):
        if d.bounded and np.all(a.rates == level) and np.all(b.rates == level):
            said = f"untestable (both at {100 * level:.0f}% on every seed and task: {name})"
    return Comparison(100 * a.mean, 100 * b.mean, 100 * d.value, low, high, poi,
                      (a.seeds, b.seeds), said)


def compare_level(a: stats.Counts, level: float, relation: str,
                  margin: float = 10.0) -> Comparison:
    """Compare a method's scored (seeds, tasks) outcomes with a level (percent).

    The interval is that of (mean success - level) (`benchmark.stats.versus_level`); P(a > b)
    is rliable's probability that a seed-task rate exceeds the level. ``seeds`` reads (seeds, 0).
    """
    d = stats.versus_level(a, level / 100)
    poi = stats.probability_of_improvement(a.rates, np.full_like(a.rates, level / 100),
                                           reps=1000)
    return Comparison(100 * a.mean, level, 100 * d.value, 100 * d.low, 100 * d.high, poi,
                      (a.seeds, 0), verdict(relation, 100 * d.low, 100 * d.high, margin))
