"""Results of a real tiny run (toy suite, smoke profile), shared by the site and submission tests.

Two reference baselines (bc, random) and one outside method (the README's worked example), two
seeds each: about 10 s. The outside method's results become a submission bundle.
"""

import shutil

import pytest
from site_runs import META, OUTSIDE, OUTSIDE_TARGET

from benchmark.runner import execute, plan


@pytest.fixture(scope="session")
def toy_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("site-runs")
    execute(plan("smoke", ["toy"], ["bc", "random", OUTSIDE_TARGET], seeds=[0, 1]),
            results_root=root / "runs", work_root=root / "work", show_progress=False, threads=1)
    return root / "runs"


@pytest.fixture
def results(toy_runs, tmp_path):
    """A results root holding the reference baselines' runs only."""
    root = tmp_path / "results"
    for method in ("bc", "random"):
        shutil.copytree(toy_runs / "smoke" / "toy" / method, root / "smoke" / "toy" / method)
    return root


@pytest.fixture
def bundle(toy_runs, tmp_path):
    """A valid submission bundle: the outside method's runs plus submission.toml."""
    root = tmp_path / "bundle"
    shutil.copytree(toy_runs / "smoke" / "toy" / OUTSIDE, root / "smoke" / "toy" / OUTSIDE)
    (root / "submission.toml").write_text(META)
    return root
