"""The benchmark's statistics: bootstrap intervals of rates and paired comparisons."""

import numpy as np
import pytest

from lim2n.bench.stats import mcnemar_exact, paired, rate_ci


def test_rate_interval_holds_the_rate_and_narrows_with_more_episodes() -> None:
    few = rate_ci([1] * 8 + [0] * 2)
    many = rate_ci([1] * 800 + [0] * 200)
    for lo, hi in (few, many):
        assert lo <= 0.8 <= hi
    assert many[1] - many[0] < (few[1] - few[0]) / 5
    # The normal approximation of the binomial: +-1.96 sqrt(p(1-p)/n) for n = 1000.
    half = 1.96 * np.sqrt(0.8 * 0.2 / 1000)
    assert many[0] == pytest.approx(0.8 - half, abs=0.01)
    assert many[1] == pytest.approx(0.8 + half, abs=0.01)


def test_rate_interval_is_deterministic_and_stratified() -> None:
    x = [1, 0, 1, 1, 0, 1, 0, 1]
    assert rate_ci(x) == rate_ci(x)
    # Two cells, each all of one kind: resampling within cells cannot move the rate.
    assert rate_ci([1] * 5 + [0] * 5, ["a"] * 5 + ["b"] * 5) == [0.5, 0.5]
    lo, hi = rate_ci([1] * 5 + [0] * 5)
    assert lo < 0.5 < hi
    assert rate_ci([]) == [0.0, 0.0]
    with pytest.raises(ValueError, match="cell keys"):
        rate_ci([1, 0], ["a"])


def test_paired_comparison_counts_discordant_pairs() -> None:
    a = [1, 1, 1, 1, 0, 1] * 10
    b = [0, 1, 0, 1, 0, 1] * 10
    p = paired(a, b)
    assert p["pairs"] == 60 and p["only_a"] == 20 and p["only_b"] == 0
    assert p["diff"] == pytest.approx(1 / 3)
    lo, hi = p["diff_ci95"]
    assert 0 < lo < 1 / 3 < hi
    assert p["p_mcnemar"] == pytest.approx(2 * 0.5**20)
    same = paired(a, a)
    assert same["diff"] == 0 and same["diff_ci95"] == [0.0, 0.0] and same["p_mcnemar"] == 1.0
    with pytest.raises(ValueError, match="pair them by episode"):
        paired([1, 0], [1])


def test_mcnemar_exact_matches_the_binomial_tail() -> None:
    from math import comb

    for b, c in ((3, 9), (0, 5), (7, 7), (12, 1)):
        n, k = b + c, min(b, c)
        want = min(1.0, 2 * sum(comb(n, i) for i in range(k + 1)) / 2**n)
        assert mcnemar_exact(b, c) == pytest.approx(want)
    assert mcnemar_exact(0, 0) == 1.0
    assert 0 < mcnemar_exact(3000, 2900) < 1  # no overflow with thousands of pairs
