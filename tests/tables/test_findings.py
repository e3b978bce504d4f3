"""The papers' findings as data, and the verdicts their intervals allow."""

import numpy as np
import pytest

from benchmark import protocol
from benchmark.agent import methods
from benchmark.stats import Counts
from benchmark.tables.findings import (
    FINDINGS,
    RELATIONS,
    Finding,
    compare,
    compare_level,
    verdict,
)
from benchmark.tables.render import _published, paper_values

EPISODES = 150  # scored episodes behind one (seed, task) rate, as at the cpu profile


def C(rates):  # noqa: N802 - reads as the counts of these rates
    return Counts.from_rates(np.asarray(rates, float), EPISODES)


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
    good = C([[0.9, 1.0], [1.0, 0.8], [0.9, 0.9]])
    bad = C([[0.1, 0.0], [0.0, 0.2], [0.1, 0.1]])
    c = compare(good, bad, "greater")
    assert c.verdict == "holds" and c.low > 0 and c.diff == pytest.approx(250 / 3)
    assert c.p_improvement.value > 0.9 and c.seeds == (3, 3)
    assert compare(bad, good, "greater").verdict == "reversed"
    assert compare(bad, good, "at_most").verdict == "holds"
    assert compare(good, C(good.rates - 0.01), "close").verdict == "holds"
    assert -100 <= c.low <= c.high <= 100


@pytest.mark.parametrize("relation", list(RELATIONS))
def test_two_methods_that_never_succeed_make_no_verdict(relation):
    zero, one = C(np.zeros((3, 2))), C(np.ones((3, 2)))
    assert compare(zero, zero, relation).verdict.startswith("untestable") and "floor" in \
        compare(zero, zero, relation).verdict
    assert "ceiling" in compare(one, one, relation).verdict
    assert compare(zero, C(np.zeros((1, 2))), relation).verdict.startswith(
        "inconclusive (too few seeds")
    almost = np.zeros((3, 2))
    almost[0, 0] = 0.1  # one success anywhere makes it a comparison again
    assert not compare(C(almost), zero, relation).verdict.startswith("untestable")


def test_one_seed_is_inconclusive_not_a_verdict():
    c = compare(C([[1.0, 1.0]]), C([[0.0, 0.0]]), "greater")
    assert c.verdict.startswith("inconclusive") and np.isnan(c.low)


def test_every_finding_names_registered_methods_tasks_and_published_values():
    paper = paper_values()
    for f in FINDINGS:
        assert f.a in methods() and (f.b in methods() if f.level is None else not f.b)
        assert set(f.tasks) <= set(protocol.get(f.suite, "cpu").tasks), f.claim
        for col in f.tasks or (f.paper_column,):
            assert col in paper[f.paper_table][f.a], (f.claim, col)
            assert f.level is not None or col in paper[f.paper_table][f.b], (f.claim, col)
        assert _published(f, paper) != "-", f.claim


def test_the_antmaze_findings_read_their_mazes_published_row():
    """Each maze's claims compare the published AntMaze averages, not Meta-World's."""
    paper = paper_values()
    by_claim = {f.claim: f for f in FINDINGS}
    medium = by_claim["UDS outperforms No Sharing on AntMaze medium"]
    assert medium.suite == "antmaze-medium"
    assert _published(medium, paper) == "26.5 vs 21.6 (+4.9)"  # Table 1; Meta-World's: 56.4 vs 33.4
    large = by_claim["CUDS comes close to the CDS oracle (within 10 points) on AntMaze large"]
    assert _published(large, paper) == "18.4 vs 22.8 (-4.4)"  # Table 3


def test_published_values_average_the_findings_tasks():
    paper = {"t": {"x": {"u": 0.2, "v": 0.6, "all": 0.1}, "y": {"u": [10.0, 1.0], "v": 30.0}}}
    f = Finding("x", "s", "multimodal", "x", "", "at_most", "t", paper_percent=100.0,
                tasks=("u", "v"), level=10.0)
    assert _published(f, paper) == "40.0 vs 10.0 (+30.0)"
    g = Finding("x", "s", "multimodal", "x", "y", "greater", "t", paper_column="all",
                paper_percent=100.0)
    assert _published(g, paper) == "-"  # y has no "all"


def test_compare_with_a_level_stays_within_what_the_rate_can_be():
    near_zero = C([[0.0, 0.0], [0.0, 0.1], [0.0, 0.0], [0.0, 0.0]])
    c = compare_level(near_zero, 10.0, "at_most")
    assert c.verdict == "holds" and c.high < 0 and c.mean_b == 10.0 and c.seeds_text == "4 / -"
    assert c.diff == pytest.approx(100 * near_zero.mean - 10.0)
    assert -10.0 <= c.low <= c.diff <= c.high <= 90.0  # a rate minus 10 points: [-10, 90]
    strong = C([[0.8, 0.9], [1.0, 0.7], [0.9, 0.9]])
    assert compare_level(strong, 50.0, "at_least").verdict == "holds"
    assert compare_level(strong, 10.0, "at_most").verdict == "contradicted"
    assert compare_level(C([[0.1, 0.1]]), 10.0, "at_most").verdict.startswith("inconcl")
    assert compare_level(C(np.zeros((3, 2))), 10.0, "at_most").verdict == "holds"


def test_a_finding_names_a_method_or_a_level_not_both():
    with pytest.raises(ValueError, match="not both"):
        Finding("x", "y", "multimodal", "bc", "oril", "at_most", "t", level=10.0)
    with pytest.raises(ValueError, match="neither"):
        Finding("x", "y", "multimodal", "bc", "", "at_most", "t")


def test_unknown_relation_refused():
    with pytest.raises(ValueError, match="relation"):
        Finding("x", "y", "doordrawer", "uds", "cuds", "bigger", "ds_table1")


def test_a_finding_without_every_task_names_the_tasks_it_lacks():
    from benchmark.tables.render import finding_rows
    from benchmark.tables.scores import Collection, Score

    coll = Collection("cpu", {})
    coll.scores = [Score("multimodal", m, t, 0, 10, 1, 10, True)
                   for m, t in (("ceborl", "dial-turn"), ("ceborl", "door-open"),
                                ("oril", "dial-turn"), ("oril", "door-open"))]
    finding = Finding("CEBORL outperforms ORIL", "test", "multimodal", "ceborl", "oril",
                      "greater", "eb_table1", tasks=("dial-turn", "door-open", "plate-slide"))
    (row,) = finding_rows(coll, {}, (finding,))
    assert row.comparison is None
    assert row.missing_text == ("no results for ceborl (missing plate-slide), "
                                "oril (missing plate-slide)")
    bc = Finding("BC near zero", "test", "multimodal", "bc", "", "at_most", "eb_table1",
                 tasks=("dial-turn",), level=10.0)
    assert finding_rows(coll, {}, (bc,))[0].missing_text == "no results for bc"
    covered = Finding("ORIL on two tasks", "test", "multimodal", "oril", "", "at_most",
                      "eb_table1", tasks=("dial-turn", "door-open"), level=10.0)
    assert finding_rows(coll, {}, (covered,))[0].comparison is not None
    coll.stale_tasks = {("multimodal", "oril", "plate-slide"), ("multimodal", "bc", "dial-turn")}
    assert finding_rows(coll, {}, (finding,))[0].missing_text == (
        "no results for ceborl (missing plate-slide), oril (missing plate-slide [stale])")
    assert finding_rows(coll, {}, (bc,))[0].missing_text == (
        "no results for bc (stale results: rerun)")


def test_a_d_cql_claim_at_a_state_profile_says_its_reward_is_not_the_papers():
    from benchmark.agent import load_method
    from benchmark.tables.render import finding_rows, findings_markdown
    from benchmark.tables.scores import Collection

    assert "39-d states" in load_method("d-cql").on_states
    d_cql = [f for f in FINDINGS if "d-cql" in (f.a, f.b)]
    others = tuple(f for f in FINDINGS if "d-cql" not in (f.a, f.b))
    assert len(d_cql) == 3
    assert not any(r.note for r in finding_rows(Collection("cpu", {}), {}, others))
    for profile, images in (("cpu", False), ("smoke", False), ("paper", True)):
        assert protocol.get("multimodal", profile).images is images
        rows = finding_rows(Collection(profile, {}), {}, tuple(d_cql))
        assert all(bool(r.note) is not images for r in rows), profile
    text = findings_markdown(Collection("cpu", {}), {})
    line = next(x for x in text.splitlines() if x.startswith("| d-CQL strong on lever-pull"))
    assert "At this profile: d-CQL's reward is minus the distance between 39-d states" in line
    assert "At this profile" not in next(x for x in text.splitlines()
                                         if x.startswith("| ORIL above near zero"))
