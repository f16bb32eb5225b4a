"""sysid.pooling: a crew's gains pooled by empirical Bayes; coverage checked on simulated crews."""

from __future__ import annotations

import numpy as np
import pytest

from data_io.errors import ParameterError
from sysid.pooling import pool_gains

Z = 1.959963984540054


def _crew(rng, n=20, mu=np.log(2.5), tau=0.3, undetermined=3):
    """Estimates of n gains (factors of m g h = 700 N m/rad) with stated log errors, some barely determined."""
    y = rng.normal(mu, tau, n)
    s = rng.uniform(0.01, 0.08, n)
    s[:undetermined] = rng.uniform(0.5, 1.0, undetermined)
    estimate = y + s * rng.standard_normal(n)
    mgh = np.full(n, 700.0)
    values = mgh * np.exp(estimate)
    intervals = [(m * np.exp(e - Z * si), m * np.exp(e + Z * si)) for m, e, si in zip(mgh, estimate, s)]
    return mgh * np.exp(y), values, intervals, mgh


def test_pooled_intervals_hold_95_percent_and_the_barely_determined_borrow_from_the_crew():
    """Over 300 simulated crews of 20 (three barely determined subjects each), the pooled 95 % intervals hold
    the truth in 93-97 % of cases; a well-determined subject takes under 5 % from the crew, a barely
    determined one over 70 %, and its pooled interval is narrower than its own in nine cases of ten (not
    always: the crew's part takes Student's quantile for a spread estimated from the crew's determined
    subjects)."""
    rng = np.random.default_rng(2601)
    hits, shares_good, shares_bad, narrower = [], [], [], []
    for _ in range(300):
        truth, values, intervals, mgh = _crew(rng)
        pooled = pool_gains(values, intervals, mgh, ["acceleration_vector"] * len(values))
        for k, (t, q) in enumerate(zip(truth, pooled)):
            hits.append(q.interval[0] <= t <= q.interval[1])
            (shares_bad if k < 3 else shares_good).append(q.crew_share)
            if k < 3:
                narrower.append(q.interval[1] - q.interval[0] < intervals[k][1] - intervals[k][0])
    assert 0.93 <= np.mean(hits) <= 0.97
    assert np.median(shares_good) < 0.05 and np.median(shares_bad) > 0.7
    assert np.mean(narrower) > 0.9


def test_pooled_intervals_hold_when_most_of_a_small_crew_is_barely_determined_and_gains_are_not_normal():
    """Crews of 10 whose gains are log-uniform over 1.2-6 m g h (the virtual crew's range, not the normal
    the pooling assumes), six of them barely determined (log errors 0.3-1.5): over 300 crews the pooled
    intervals hold the truth for at least 92 % of all subjects and at least 90 % of the barely determined
    (with DerSimonian-Laird's tau^2 and normal quantiles they held 90 % and 86 %)."""
    rng = np.random.default_rng(2604)
    hits, barely = [], []
    for _ in range(300):
        y = rng.uniform(np.log(1.2), np.log(6.0), 10)
        s = rng.uniform(0.01, 0.08, 10)
        s[:6] = rng.uniform(0.3, 1.5, 6)
        estimate = y + s * rng.standard_normal(10)
        mgh = np.full(10, 650.0)
        intervals = [(m * np.exp(e - Z * si), m * np.exp(e + Z * si)) for m, e, si in zip(mgh, estimate, s)]
        pooled = pool_gains(mgh * np.exp(estimate), intervals, mgh, ["acceleration_vector"] * 10)
        inside = [q.interval[0] <= t <= q.interval[1] for t, q in zip(mgh * np.exp(y), pooled)]
        hits += inside
        barely += inside[:6]
    assert np.mean(hits) >= 0.92 and np.mean(barely) >= 0.90, (np.mean(hits), np.mean(barely))


def test_an_interval_reaching_zero_takes_the_crews_gain():
    rng = np.random.default_rng(2602)
    truth, values, intervals, mgh = _crew(rng, undetermined=0)
    intervals[0] = (-500.0, 3000.0)
    pooled = pool_gains(values, intervals, mgh, ["ship_vertical"] * len(values))
    assert pooled[0].crew_share > 0.99
    assert pooled[0].value == pytest.approx(700.0 * pooled[0].crew_factor, rel=0.02)


def test_each_error_reference_has_its_own_crew():
    """Two references whose gains differ by a factor of 2: each subject is pooled towards their own group."""
    rng = np.random.default_rng(2603)
    a = _crew(rng, n=8, mu=np.log(2.0), tau=0.1, undetermined=1)
    b = _crew(rng, n=8, mu=np.log(4.0), tau=0.1, undetermined=1)
    values = np.concatenate((a[1], b[1]))
    pooled = pool_gains(values, a[2] + b[2], np.concatenate((a[3], b[3])), ["acceleration_vector"] * 8
                        + ["ship_vertical"] * 8)
    assert pooled[0].crew_factor == pytest.approx(2.0, rel=0.15)
    assert pooled[8].crew_factor == pytest.approx(4.0, rel=0.15)


def test_bad_input():
    with pytest.raises(ParameterError, match="at least 3"):
        pool_gains([1.0, 2.0], [(0.5, 1.5), (1.5, 2.5)], [1.0, 1.0], ["a", "a"])
    with pytest.raises(ParameterError, match="mgh"):
        pool_gains([1.0] * 3, [(0.5, 1.5)] * 3, [1.0, 0.0, 1.0], ["a"] * 3)
