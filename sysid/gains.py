"""Personal balance gains from recordings (thesis section 5.4.2, Table 5.3).

For each trial, the human-ship reaction moment about one axis is regressed on
the acceleration-vector angle about the same axis (eqs. 5.15-5.16); the
slopes of all of a subject's trials are averaged with their Pearson
correlation coefficients as weights: k = sum(r_i s_i) / sum(r_i).  The result
is the subject's roll gain k1 or pitch gain k2 of the sensory controller
(eq. 5.27).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_io.errors import ParameterError


@dataclass(frozen=True)
class TrialFit:
    slope: float  # N m/rad
    intercept: float  # N m
    correlation: float  # Pearson r
    samples: int


@dataclass(frozen=True)
class GainEstimate:
    gain: float  # N m/rad, the correlation-weighted mean slope (Table 5.3's "Total")
    trials: tuple[TrialFit, ...]

    @property
    def weighted_slopes(self) -> np.ndarray:
        """Each trial's slope x r / sum(r): Table 5.3's third column."""
        r = np.array([t.correlation for t in self.trials])
        s = np.array([t.slope for t in self.trials])
        return s * r / r.sum()


def fit_trial(acceleration_angle, moment) -> TrialFit:
    """Least-squares line moment = slope * angle + intercept, with Pearson's r."""
    x, y = np.asarray(acceleration_angle, float).ravel(), np.asarray(moment, float).ravel()
    if x.shape != y.shape or x.size < 3:
        raise ParameterError(f"need matching angle and moment samples (at least 3), got {x.size} and {y.size}",
                             name="moment" if x.size >= 3 else "acceleration_angle",
                             expected="angle and moment of one length, at least 3 samples")
    good = np.isfinite(x) & np.isfinite(y)
    if not np.all(good):
        bad = int(np.argmin(good))
        raise ParameterError(f"angle or moment is not finite at sample {bad}",
                             name=f"{'acceleration_angle' if not np.isfinite(x[bad]) else 'moment'}[sample {bad}]",
                             expected="finite values in every sample")
    if np.std(x) == 0 or np.std(y) == 0:
        raise ParameterError("angle or moment is constant: no slope can be fitted",
                             name="acceleration_angle" if np.std(x) == 0 else "moment", expected="samples that vary")
    slope, intercept = np.polyfit(x, y, 1)
    return TrialFit(float(slope), float(intercept), float(np.corrcoef(x, y)[0, 1]), int(x.size))


def weighted_gain(slopes, correlations) -> float:
    """Table 5.3: sum(r_i s_i) / sum(r_i), every r_i positive (a trial whose moment does not rise
    with the acceleration angle says nothing about a restoring gain, and a negative weight would
    take the mean outside the range of the slopes)."""
    s, r = np.asarray(slopes, float), np.asarray(correlations, float)
    if s.shape != r.shape or s.size == 0:
        raise ParameterError("slopes and correlations must be non-empty and of equal length",
                             name="slopes" if s.size == 0 else "correlations",
                             expected="one correlation per slope, at least one")
    if np.any(r <= 0):
        bad = int(np.argmax(r <= 0))
        raise ParameterError(f"trial {bad}: correlation {r[bad]:.3g} is not positive; leave the trial out "
                             "(Table 5.3 weights slopes by positive correlations)", name=f"correlations[{bad}]",
                             expected="positive correlations")
    return float((s * r).sum() / r.sum())


def identify_gain(trials) -> GainEstimate:
    """Gain from several trials, each an (acceleration_angle, moment) pair of arrays."""
    fits = tuple(fit_trial(a, m) for a, m in trials)
    return GainEstimate(weighted_gain([f.slope for f in fits], [f.correlation for f in fits]), fits)
