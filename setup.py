"""Package discovery that pyproject.toml cannot state: ship ``datasets/`` as package data.

``datasets/`` (dataset specs, cards and reference manifests) is data, not a Python package: an
importable ``datasets`` would shadow Hugging Face's. A wheel installs it as ``rewardless_datasets``
(read by `benchmark.paths.datasets_root`), and its ``<ns>/<name>-vN`` folders are listed so that
setuptools does not warn about them. Everything else is configured in pyproject.toml.
"""

from setuptools import find_namespace_packages, setup

DATASETS = "rewardless_datasets"

setup(
    packages=[
        *find_namespace_packages(include=["benchmark*", "baselines*"]),
        DATASETS,
        *(f"{DATASETS}.{name}" for name in find_namespace_packages(where="datasets")),
    ],
    package_dir={DATASETS: "datasets"},
)
