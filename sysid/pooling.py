"""A crew's gains identified together: partial pooling by an empirical-Bayes normal model.

Each subject's identification (:func:`sysid.coverage.calibrated_gains`) gives,
per gain, an estimate and a 95 % interval. Across a crew the gains, as factors
of the subject's own m g h (mass, gravity, upright CoM height: what a person
of any size needs at least), are alike: ``y_i = log(k_i / (m_i g h_i))`` is
modelled as drawn from ``N(mu, tau^2)``, one ``mu`` and ``tau`` per error
reference (the two laws need different gains; a reference with fewer than
:data:`MIN_GROUP` determined subjects shares the whole crew's: a spread cannot be
estimated from subjects the data barely determine). Each subject's estimate is
``y_hat_i ~ N(y_i, s_i^2)``, ``s_i`` from its interval in log space (the
wider side, so an asymmetric interval is not narrowed; an interval reaching
zero or below gives ``s_i`` of :data:`UNDETERMINED`: the data say nothing).

``mu`` and ``tau^2`` by Paule and Mandel's estimator (``tau^2 >= 0`` where the
generalised Q statistic equals its expectation, a one-dimensional root): the
DerSimonian-Laird moment estimator used before underestimates ``tau^2`` when
most of a group is barely determined, and its pooled intervals then held
86-90 % of the truth on crews whose gains are log-uniform over 1.2-6 m g h
with six of ten barely determined (``tests/test_pooling.py``). The posterior
of ``y_i`` given the crew is normal with weight ``w_i = tau^2 / (tau^2 +
s_i^2)`` on the subject's own estimate::

    mean_i = mu + w_i (y_hat_i - mu),   var_i = w_i s_i^2 + (1 - w_i)^2 var(mu_hat)

and ``1 - w_i`` is how much came from the crew (:attr:`PooledGain.crew_share`).
The 95 % interval's quantile is ``w_i 1.96 + (1 - w_i) t``, ``t`` Student's
0.975 quantile with the group's determined subjects minus one degrees of
freedom: the crew's part predicts a new member from a spread estimated on a
few subjects. ``tau`` is at least :data:`SPREAD_FLOOR` (0.3 in log units, a
factor of 1.35): on the benchmark's crew of 20 the acceleration-vector group
had four determined subjects who happened to agree, ``tau`` came out near zero
and the pooled intervals held 80 % (``benchmarks/RESULTS.md``,
identification_coverage). The floor is an assumption, stated: that the
persons of a crew differ in k / (m g h) by at least that much (the virtual
crew's gains span 1.2-6, a log spread of 0.46).
A well-determined subject (a few per cent) keeps its own estimate; one whose
interval spans zero gets the crew's, with the crew's spread as its interval.
Why this and not a full hierarchical model: with a normal prior and
estimates whose errors are stated it is the same posterior, up to the
uncertainty in ``tau`` (second order for 20 subjects), in closed form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import optimize, stats

from data_io.errors import ParameterError

__all__ = ["DETERMINED", "MIN_GROUP", "UNDETERMINED", "PooledGain", "pool_gains"]

#: fewest determined subjects (log error under :data:`DETERMINED`) of an error reference that get their own crew
#: distribution; a reference with fewer shares the whole crew's
MIN_GROUP = 4
#: s_i (log units) under which a subject's estimate says something about the crew's spread (a 95 % interval
#: narrower than a factor of e^(2 x 1.96 x 0.5) = 7)
DETERMINED = 0.5
#: log units, the least spread of persons' gains a crew is pooled with (a factor of 1.35 either way): a few
#: determined subjects who happen to agree do not make everyone alike
SPREAD_FLOOR = 0.3
#: s_i (log units) of an interval that reaches zero: a factor of e^3 = 20 either way
UNDETERMINED = 3.0
_Z = 1.959963984540054


@dataclass(frozen=True)
class PooledGain:
    """One subject's gain after pooling; N m/rad."""

    value: float  # the posterior mean, back from log space (the median of the posterior)
    interval: tuple  # (low, high) 95 %
    own: float  # the subject's own estimate
    own_interval: tuple
    crew_share: float  # 1 - w_i: the fraction of the estimate that came from the crew (0: all own)
    crew_factor: float  # exp(mu): the crew's typical k / (m g h) for this subject's reference
    crew_spread: float  # tau, log units


def _log_estimate(value: float, interval: tuple, mgh: float) -> tuple[float, float]:
    low, high = interval
    if not (np.isfinite(value) and value > 0 and np.isfinite(low) and np.isfinite(high)) or low <= 0:
        y = np.log(value / mgh) if np.isfinite(value) and value > 0 else 0.0
        return y, UNDETERMINED
    y = np.log(value / mgh)
    s = max(np.log(high / value), np.log(value / low)) / _Z
    return float(y), float(max(s, 1e-6))


def _paule_mandel(y: np.ndarray, s: np.ndarray, floor: float = 0.0) -> tuple[float, float, float]:
    """(mu, tau^2, var(mu_hat)) of y_i ~ N(mu, tau^2 + s_i^2): tau^2 where the generalised Q statistic
    equals its expectation n - 1 (zero when it falls short at tau^2 = 0), and at least ``floor**2``."""
    n = len(y)

    def excess(tau2):
        v = 1.0 / (s**2 + tau2)
        mu = np.sum(v * y) / np.sum(v)
        return float(np.sum(v * (y - mu) ** 2) - (n - 1))

    tau2 = 0.0
    if n > 1 and excess(0.0) > 0:
        high = max(1.0, 10.0 * float(np.var(y)))
        while excess(high) > 0:
            high *= 10.0
        tau2 = float(optimize.brentq(excess, 0.0, high, xtol=1e-12))
    tau2 = max(tau2, float(floor) ** 2)
    v = 1.0 / (s**2 + tau2)
    mu = float(np.sum(v * y) / np.sum(v))
    return mu, tau2, float(1.0 / np.sum(v))


def pool_gains(values: Sequence[float], intervals: Sequence[tuple], mgh: Sequence[float],
               references: Sequence[str]) -> list[PooledGain]:
    """Partial pooling of one gain (k1 or k2) over a crew (module docstring).

    values: each subject's estimate (N m/rad); intervals: their 95 %
    intervals; mgh: each subject's m g h (N m/rad); references: each
    subject's error reference. At least three subjects.
    """
    n = len(values)
    if n < 3 or not (len(intervals) == len(mgh) == len(references) == n):
        raise ParameterError(f"{n} values, {len(intervals)} intervals, {len(mgh)} m g h, {len(references)} "
                             "references", name="values", expected="the same number (at least 3) of each")
    if not all(np.isfinite(m) and m > 0 for m in mgh):
        raise ParameterError(f"{list(mgh)!r}", name="mgh", expected="positive finite m g h of every subject")
    estimates = [_log_estimate(float(v), tuple(i), float(m)) for v, i, m in zip(values, intervals, mgh)]
    y = np.array([e[0] for e in estimates])
    s = np.array([e[1] for e in estimates])
    references = list(references)
    groups = {}
    for ref in set(references):
        members = np.array([r == ref for r in references])
        # the group's own spread needs subjects who say something about it: barely determined ones do not
        informative = members & (s < DETERMINED)
        groups[ref] = members if informative.sum() >= MIN_GROUP else np.ones(n, bool)
    out = []
    for i in range(n):
        members = groups[references[i]]
        mu, tau2, var_mu = _paule_mandel(y[members], s[members], floor=SPREAD_FLOOR)
        w = tau2 / (tau2 + s[i] ** 2) if tau2 + s[i] ** 2 > 0 else 1.0
        mean = mu + w * (y[i] - mu)
        var = w * s[i] ** 2 + (1 - w) ** 2 * var_mu
        # the crew's part is a prediction for a new member of a crew whose spread is estimated from the
        # group: Student's t with the group's degrees of freedom, the subject's own part normal
        quantile = w * _Z + (1 - w) * stats.t.ppf(0.975, max(int((members & (s < DETERMINED)).sum()) - 1, 1))
        half = quantile * np.sqrt(var)
        out.append(PooledGain(value=float(mgh[i] * np.exp(mean)),
                              interval=(float(mgh[i] * np.exp(mean - half)), float(mgh[i] * np.exp(mean + half))),
                              own=float(values[i]), own_interval=tuple(map(float, intervals[i])),
                              crew_share=float(1 - w), crew_factor=float(np.exp(mu)), crew_spread=float(np.sqrt(tau2))))
    return out
