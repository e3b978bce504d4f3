"""Where the package finds its shipped files and writes its outputs, in a checkout and installed.

"Installed" is simulated by pointing `benchmark.paths` at a folder that is no checkout (as
``site-packages`` is); `.ci/wheel-smoke` checks the same with a real wheel in a fresh venv.
"""

import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from benchmark import paths
from benchmark.data import spec as spec_mod

REPO = Path(__file__).resolve().parents[1]
CHECKOUT_IDS = spec_mod.available_ids()
ROOTS = [(paths.results_root, paths.RESULTS_VAR, ("leaderboard", "results"), "results"),
         (paths.tables_root, paths.TABLES_VAR, ("leaderboard", "tables"), "tables"),
         (paths.runs_root, paths.RUNS_VAR, ("runs", "checkpoints"), "checkpoints"),
         (paths.submissions_root, paths.SUBMISSIONS_VAR, ("leaderboard", "submissions"),
          "submissions"),
         (paths.site_root, paths.SITE_VAR, ("leaderboard", "site"), "site")]


@pytest.fixture(autouse=True)
def _no_root_variables(monkeypatch):
    for _, variable, _, _ in ROOTS:
        monkeypatch.delenv(variable, raising=False)


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """The package as if installed: its parent is a bare site-packages, the cwd elsewhere."""
    site = tmp_path / "site-packages"
    (site / "datasets").mkdir(parents=True)  # Hugging Face's package, say: no checkout marker
    monkeypatch.setattr(paths, "PACKAGE_PARENT", site)
    # A name no editable install of this checkout maps (``make install`` maps the real one).
    monkeypatch.setattr(paths, "DATASETS_PACKAGE", "rewardless_datasets_under_test")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    spec_mod.get_spec.cache_clear()
    yield site
    spec_mod.get_spec.cache_clear()


def test_this_checkout_is_found():
    assert paths.checkout() == REPO
    assert paths.datasets_root() == REPO / "datasets"


@pytest.mark.parametrize(("resolve", "variable", "in_checkout", "installed_name"), ROOTS)
def test_checkout_default_is_the_repository_folder(resolve, variable, in_checkout,
                                                   installed_name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the working directory does not matter in a checkout
    assert resolve() == REPO.joinpath(*in_checkout)


@pytest.mark.parametrize(("resolve", "variable", "in_checkout", "installed_name"), ROOTS)
def test_installed_default_is_under_the_working_directory(resolve, variable, in_checkout,
                                                          installed_name, installed):
    assert paths.checkout() is None
    assert resolve() == Path.cwd() / "rewardless" / installed_name
    assert not str(resolve()).startswith(str(installed))


@pytest.mark.parametrize(("resolve", "variable", "in_checkout", "installed_name"), ROOTS)
def test_variable_beats_default_and_argument_beats_variable(resolve, variable, in_checkout,
                                                            installed_name, tmp_path,
                                                            monkeypatch):
    monkeypatch.setenv(variable, str(tmp_path / "from-env"))
    assert resolve() == tmp_path / "from-env"
    assert resolve(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(variable, "relative")  # made absolute against the cwd it was read in
    assert resolve() == tmp_path / "relative"


def test_a_folder_is_a_checkout_only_with_all_its_markers(tmp_path, monkeypatch):
    monkeypatch.setattr(paths, "PACKAGE_PARENT", tmp_path)
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "datasets").mkdir()
    assert paths.checkout() is None
    (tmp_path / "leaderboard").mkdir()
    assert paths.checkout() == tmp_path


def test_installed_specs_come_from_the_package_data(installed, monkeypatch):
    assert paths.checkout() is None
    shutil.copytree(REPO / "datasets", installed / paths.DATASETS_PACKAGE)
    monkeypatch.syspath_prepend(str(installed))
    assert paths.datasets_root() == installed / paths.DATASETS_PACKAGE
    assert spec_mod.available_ids() == CHECKOUT_IDS
    spec = spec_mod.get_spec("doordrawer/multitask-tiny-v1")
    assert spec.folder == installed / paths.DATASETS_PACKAGE / "doordrawer" / "multitask-tiny-v1"
    assert spec.hash  # reads spec.toml from the package data


def test_installed_without_package_data_says_so(installed):
    with pytest.raises(FileNotFoundError, match="rewardless_datasets_under_test"):
        paths.datasets_root()


def test_cli_resolves_roots_when_it_runs_not_when_imported(tmp_path, monkeypatch):
    from benchmark.cli import app

    monkeypatch.setenv(paths.RESULTS_VAR, str(tmp_path / "results"))
    monkeypatch.setenv(paths.TABLES_VAR, str(tmp_path / "tables"))
    out = CliRunner().invoke(app, ["tables", "--profile", "smoke", "--no-curves"])
    assert out.exit_code == 0, out.output
    assert (tmp_path / "tables" / "smoke").is_dir()
    assert str(tmp_path / "tables" / "smoke") in out.output
