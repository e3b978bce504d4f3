"""The papers' findings as data, and the verdicts their intervals allow."""

import numpy as np
import pytest

from benchmark.agent import methods
from benchmark.tables.findings import FINDINGS, Finding, compare, verdict
from benchmark.tables.render import paper_values


@pytest.mark.parametrize("relation, low, high, expected", [
    ("greater", 1.0, 5.0, "holds"), ("greater", -5.0, -1.0, "reversed"),
    ("greater", -1.0, 5.0, "inconclusive"),
    ("at_least", 0.5, 2.0, "holds"), ("at_least", -3.0, -0.5, "contradicted"),
    ("at_least", -3.0, 2.0, "consistent (interval includes 0)"),
    ("at_most", -3.0, -0.5, "holds"), ("at_most", 0.5, 2.0, "contradicted"),
    ("at_most", -3.0, 2.0, "consistent (interval includes 0)"),
    ("close", -9.0, 9.0, "holds"), ("close", 11.0, 30.0, "contradicted"),
    ("close", -30.0, -11.0, "contradicted"), ("close", -5.0, 15.0, "inconclusive"),
])
def test_verdicts_follow_the_interval(relation, low, high, expected):
    assert verdict(relation, low, high, margin=10.0) == expected


def test_compare_on_clear_and_reversed_differences():
    good = np.array([[0.9, 1.0], [1.0, 0.8], [0.9, 0.9]])
    bad = np.array([[0.1, 0.0], [0.0, 0.2], [0.1, 0.1]])
    c = compare(good, bad, "greater")
    assert c.verdict == "holds" and c.low > 0 and c.diff == pytest.approx(250 / 3)
    assert c.p_improvement.value > 0.9 and c.seeds == (3, 3)
    assert compare(bad, good, "greater").verdict == "reversed"
    assert compare(bad, good, "at_most").verdict == "holds"
    assert compare(good, good + 0.01, "close").verdict == "holds"


def test_one_seed_is_inconclusive_not_a_verdict():
    c = compare(np.array([[1.0, 1.0]]), np.array([[0.0, 0.0]]), "greater")
    assert c.verdict.startswith("inconclusive") and np.isnan(c.low)


def test_every_finding_names_registered_methods_with_published_averages():
    paper = paper_values()
    for f in FINDINGS:
        assert f.a in methods() and f.b in methods()
        col = f.paper_column
        assert col in paper[f.paper_table][f.a] and col in paper[f.paper_table][f.b]


def test_unknown_relation_refused():
    with pytest.raises(ValueError, match="relation"):
        Finding("x", "y", "doordrawer", "uds", "cuds", "bigger", "ds_table1")
