"""Policies that drive the envs: classical baselines here; SB3 SAC set-up joins them later."""

from lim2n.policies.reactive import GapFollower

__all__ = ["GapFollower"]
