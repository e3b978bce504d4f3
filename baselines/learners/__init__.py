"""Offline RL learners shared by the baselines."""

from baselines.learners.cql import CQL, ActorCritic, Config

__all__ = ["CQL", "ActorCritic", "Config"]
