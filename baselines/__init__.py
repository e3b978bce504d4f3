"""Rewardless baselines: one readable file per method, composed from shared learners.

Each method file registers itself with ``@benchmark.agent.method``; the package makes them known
to the library through the ``rewardless.methods`` entry points in pyproject.toml, like any outside
package would. Their per-suite/profile config overrides are the data files in `CONFIGS`.
"""

CONFIGS = "baselines.configs"
"""Package of the baselines' override files ``<suite>-<profile>.toml`` (`benchmark.configs`)."""
