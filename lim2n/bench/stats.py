"""The benchmark's statistics: bootstrap confidence intervals of rates, and paired comparisons.

Every rate of ``summary.json`` gets a 95% percentile bootstrap interval. The episodes of a
rate come in cells (map x test x scenario x method) of fixed size, so the bootstrap resamples
within each cell (a stratified bootstrap): the interval says how much the rate would move
with other seeds of the same tests, not with other tests. A rate of 0 or 1 in every cell has
a point as its interval; results.md says so where it happens.

Methods meet the same episodes (same map, test and seed: the same start and walkers), so two
methods are compared pair by pair: the difference in success with its bootstrap interval
over the pairs, and McNemar's exact test on the discordant pairs.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence

import numpy as np

RESAMPLES = 2000
"""Bootstrap resamples of every interval."""
LEVEL = 0.95


def rate_ci(
    successes: Sequence[bool | int],
    cells: Sequence[Hashable] | None = None,
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> list[float]:
    """The 95% stratified bootstrap interval ``[lo, hi]`` (to 4 decimals) of the mean of the
    0/1 outcomes ``successes``; ``cells`` (one key per outcome) are the strata, resampled
    within.

    Resampling n 0/1 outcomes with replacement draws their count of ones from
    Binomial(n, share), so each cell costs one binomial draw per resample."""
    x = np.asarray(successes, dtype=float)
    n = len(x)
    if n == 0:
        return [0.0, 0.0]
    keys = [0] * n if cells is None else list(cells)
    if len(keys) != n:
        raise ValueError(f"rate_ci: {n} outcomes but {len(keys)} cell keys")
    groups: dict[Hashable, list[int]] = {}
    for i, key in enumerate(keys):
        groups.setdefault(key, []).append(i)
    rng = np.random.default_rng(seed)
    totals = np.zeros(resamples)
    for members in groups.values():
        totals += rng.binomial(len(members), float(x[members].mean()), resamples)
    lo, hi = np.quantile(totals / n, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    return [round(float(lo), 4), round(float(hi), 4)]


def paired(
    a: Sequence[bool | int],
    b: Sequence[bool | int],
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> dict[str, float | int | list[float]]:
    """``a`` against ``b`` on the same episodes (outcome ``a[i]`` and ``b[i]`` of episode i):
    pairs, the difference of the rates ``diff`` = rate(a) - rate(b) with its 95% bootstrap
    interval over the pairs, the discordant counts (``only_a``, ``only_b``) and McNemar's
    exact two-sided p-value."""
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.shape != y.shape:
        raise ValueError(f"paired: {len(x)} outcomes against {len(y)}; pair them by episode")
    n = len(x)
    if n == 0:
        return {"pairs": 0, "diff": 0.0, "diff_ci95": [0.0, 0.0], "only_a": 0, "only_b": 0,
                "p_mcnemar": 1.0}  # fmt: skip
    d = x - y
    rng = np.random.default_rng(seed)
    means = d[rng.integers(0, n, (resamples, n))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - LEVEL) / 2, (1 + LEVEL) / 2])
    only_a, only_b = int((d > 0).sum()), int((d < 0).sum())
    return {
        "pairs": n,
        "diff": float(d.mean()),
        "diff_ci95": [round(float(lo), 4), round(float(hi), 4)],
        "only_a": only_a,
        "only_b": only_b,
        "p_mcnemar": mcnemar_exact(only_a, only_b),
    }


def mcnemar_exact(b: int, c: int) -> float:
    """McNemar's exact two-sided p-value for ``b`` and ``c`` discordant pairs: twice the
    Binomial(b + c, 1/2) tail at the smaller count, at most 1."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    # Sum in log space: C(n, i) / 2^n overflows a float for a few thousand pairs.
    logs = [math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1) for i in range(k + 1)]
    top = max(logs)
    tail = math.exp(top - n * math.log(2)) * sum(math.exp(v - top) for v in logs)
    return float(min(1.0, 2.0 * tail))


__all__ = ["LEVEL", "RESAMPLES", "mcnemar_exact", "paired", "rate_ci"]
