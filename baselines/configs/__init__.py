"""Per-suite, per-profile config overrides of the reference baselines, kept as data files.

A file ``<suite>-<profile>.toml`` here changes the paper defaults of the baselines' `Config`s for
that suite and profile only; without a file every baseline runs its paper defaults. The format and
its checks (unknown keys, wrong types and unknown methods are errors naming the file) are
`benchmark.configs`'s; every baseline declares this package with ``configs=baselines.CONFIGS``.
An outside method never reads these files: it declares its own package, or none.
"""
