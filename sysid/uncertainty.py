"""A subject's gain uncertainty carried into what the study predicts: draws, bands, falls, stability.

An identified subject is not one controller but a distribution of them: the 95 % intervals of
their gains. The study's predictions are made with draws from it (:func:`gain_distribution`),
and what it predicts is reported as bands, not as the point estimate's numbers alone:

- :func:`trial_band`: every draw simulated on the trial's recorded ship motion
  (``diagrams.sea_trial.simulate_batch``, the compiled engine; the same inputs as the point
  estimate's :func:`sysid.identification.predict_response`, its ankle at the identified pivot):
  the fraction of draws that fall, the simulated CoM-angle sway (RMS about its mean, person
  frame, seen from A, eq. 5.23) as a 95 % range, the fraction whose CoM's ground projection leaves
  the base of support though they did not reach the fall angle, the per-frame 95 % envelope of the CoM angle
  over the draws that stand, how much of the recording lies inside it, and the predicted MII rate
  (the model's centre of force at the sole leaving the measured base of support,
  ``diagrams.studies.mii_criteria.predicted_mii_events``) as a 95 % range;
- :func:`upright_stability`: the fraction of draws whose closed loop (plant and sensory
  controller, linearized by Drake at the upright posture on a level, still deck, section 5.7)
  has every eigenvalue in the left half plane, and the range of the largest real part.

What a band is and is not: it is the spread that the gains' uncertainty alone puts on the
prediction. It does not contain the person's own motor noise or a delay the model does not
simulate, so a recording may leave a narrow envelope for reasons other than the gains; the
fraction of recorded frames inside the envelope is reported beside it, not assumed.

Where the draws come from (:class:`GainDistribution`'s ``source``):

- ``"calibrated"``: the bias-corrected values and intervals of
  :func:`sysid.coverage.calibrated_gains` (the parametric bootstrap by simulation, the intervals
  that hold the truth at their stated rate on a virtual crew: ``benchmarks/identification_coverage.py``);
- ``"block_bootstrap"``: the equation-error fit's block-bootstrap intervals (sampling spread only;
  they under-cover when the estimator is biased: the same benchmark's ``block_coverage``), used
  only when no calibration was made, and said so;
- for each quantity, an independent normal with the interval's half-width as 1.96 standard
  deviations (the resimulations are too few to estimate correlations between the gains).

A subject whose gain interval reaches zero (or m g h, below which nobody stands) is not determined by their recordings
(:attr:`GainDistribution.determined` False): their draws still run, and the fraction that fall
says what the point estimate alone would hide.

The closed loop is linear in the gains (eq. 5.27: each moment is ``a k h (e + rf e')``, the
plant's dynamics linear in the moments), so :func:`upright_stability` linearizes five controllers
once (none, unit k1, unit k2 and their rate terms) and combines their state matrices per draw,
exact to rounding (``tests/test_uncertainty.py`` checks it against Drake's linearization of a
random draw).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from data_io.checks import check_count
from data_io.errors import ParameterError
from diagrams.parameters import PendulumParameters
from diagrams.sea_trial import TrialSpec, simulate_batch
from diagrams.studies.mii_criteria import BaseOfSupportRectangle, capture_support, predicted_mii_events
from diagrams.studies.stability import linearize_closed_loop
from diagrams.systems.controllers import SensoryControllerParameters
from sysid.identification import GainIdentification, TrialResponse, at_response_frames, prediction_inputs
from sysid.posture import com_angles_from_deck_point

__all__ = ["DRAWS", "MAX_DRAWS", "GainDistribution", "TrialBand", "UprightStability", "gain_distribution",
           "trial_band", "upright_stability"]

#: draws of a subject's gains the study simulates each trial with (a count; each is one compiled
#: trial of the batch engine)
DRAWS = 40
#: most draws a band is made of, checked before any is simulated
MAX_DRAWS = 5000
#: the band's coverage: 95 %, the percentiles 2.5 and 97.5 over the draws
BAND = (2.5, 97.5)
#: the quantities drawn, in the columns of :attr:`GainDistribution.values`
DRAWN = ("roll_gain", "pitch_gain", "rate_factor")


@dataclass(frozen=True, kw_only=True)
class GainDistribution:
    """Draws of one subject's law (module docstring); gains N m/rad, rate factor s."""

    source: str  # "calibrated" or "block_bootstrap"
    centre: np.ndarray  # (3,) roll gain, pitch gain, rate factor: the distribution's centre
    spread: np.ndarray  # (3,) their standard deviations (the 95 % half-widths / 1.96)
    values: np.ndarray  # (D, 3) the draws
    law: SensoryControllerParameters  # the simulated law the draws vary (distribution, reference, scaling)
    determined: bool  # False when a gain's 95 % interval reaches the floor (zero, or m g h) (module docstring)

    def controllers(self) -> list[SensoryControllerParameters]:
        """One controller per draw (``law`` with the draw's gains and rate factor)."""
        return [self.law.replace(roll_gain=float(k1), pitch_gain=float(k2), rate_factor=float(rf))
                for k1, k2, rf in self.values]


def _half_width(interval) -> float:
    low, high = interval
    return (float(high) - float(low)) / 2.0


def gain_distribution(fit: GainIdentification, law: SensoryControllerParameters, *, calibrated=None,
                      count: int = DRAWS, seed: int = 0, floor: float = 0.0) -> GainDistribution:
    """``count`` draws of the law ``law`` (the controller the study simulates) with the uncertainty of its gains.

    ``calibrated``: a :class:`sysid.coverage.CalibratedGains` of the same fit (its corrected values and
    intervals are the draws' centre and spread), else the fit's block-bootstrap intervals about
    ``law``'s own gains. ``floor``: N m/rad, the gain below which no person stands (m g h for a
    subject, :mod:`sysid.diagnostics`): an interval reaching it marks the draws not determined. Raises
    ``ParameterError`` when the fit has no intervals (``bootstrap=0``): a point estimate is not a
    distribution.
    """
    check_count(count, "count", MAX_DRAWS, what="draws of the gains", limit_name="sysid.uncertainty.MAX_DRAWS")
    if count < 2:
        raise ParameterError(f"{count!r}", name="count", expected="at least 2 draws")
    if calibrated is not None:
        centre = np.array([calibrated.values[q] for q in DRAWN], float)
        half = np.array([_half_width(calibrated.intervals[q]) for q in DRAWN])
        bounds = [calibrated.intervals[q] for q in DRAWN[:2]]
        source = "calibrated"
    else:
        needed = ("roll_gain", "pitch_gain", "roll_rate_factor", "pitch_rate_factor")
        if not all(q in fit.intervals for q in needed):
            raise ParameterError("the identification has no intervals", name="fit.intervals",
                                 expected="an identification with bootstrap intervals (bootstrap > 0) or a "
                                          "calibration")
        centre = np.array([law.roll_gain, law.pitch_gain, law.rate_factor], float)
        half = np.array([_half_width(fit.intervals["roll_gain"]), _half_width(fit.intervals["pitch_gain"]),
                         0.5 * (_half_width(fit.intervals["roll_rate_factor"])
                                + _half_width(fit.intervals["pitch_rate_factor"]))])
        bounds = [fit.intervals["roll_gain"], fit.intervals["pitch_gain"]]
        source = "block_bootstrap"
    spread = np.abs(half) / 1.96
    if not np.all(np.isfinite(centre)) or not np.all(np.isfinite(spread)):
        raise ParameterError(f"centre {centre} and spread {spread}", name="fit",
                             expected="finite gains, rate factor and intervals")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2026,)))
    values = centre + spread * rng.standard_normal((int(count), 3))
    determined = all(float(low) > floor for low, _ in bounds)
    return GainDistribution(source=source, centre=centre, spread=spread, values=values, law=law,
                            determined=determined)


@dataclass(frozen=True, kw_only=True)
class TrialBand:
    """One trial predicted with every draw (:func:`trial_band`); angles rad, person frame, seen from A."""

    trial: str
    fell: np.ndarray  # (D,) bool: the draws that fell (the simulation's fall angle)
    #: (D,) bool: draws that stood but whose CoM's ground projection left the base of support (a pinned-ankle
    #: model can lean on a law softer than m g h far past its feet without reaching the fall angle)
    beyond_feet: np.ndarray
    sway: np.ndarray  # (D, 2) the simulated CoM angle's RMS about its mean, roll and pitch (NaN: fell)
    mii_rate: np.ndarray  # (D,) predicted MIIs per minute (NaN: fell)
    time: np.ndarray  # (K,) s from the first valid frame: the envelope's frames
    low: np.ndarray  # (K, 2) the CoM angle's 2.5th percentile over the standing draws
    median: np.ndarray  # (K, 2)
    high: np.ndarray  # (K, 2) its 97.5th percentile
    recorded: np.ndarray  # (K, 2) the recording's CoM angle at those frames
    #: (K, 2) each, the same envelope of the CoM angle from the inertial vertical (the Appendix C page's frame)
    low_inertial: np.ndarray
    high_inertial: np.ndarray
    recorded_sway: np.ndarray  # (2,) the recording's RMS about its mean

    @property
    def draws(self) -> int:
        return len(self.fell)

    @property
    def fell_fraction(self) -> float:
        return float(np.mean(self.fell))

    @property
    def lost_balance_fraction(self) -> float:
        """The draws that fell or whose CoM left the feet: a person would have stepped or fallen."""
        return float(np.mean(self.fell | self.beyond_feet))

    def inside_fraction(self) -> np.ndarray:
        """(2,) fraction of the recorded frames inside the envelope (NaN when every draw fell)."""
        if len(self.time) == 0:
            return np.full(2, np.nan)
        inside = (self.recorded >= self.low) & (self.recorded <= self.high)
        return inside.mean(axis=0)

    def _range(self, values) -> tuple[float, float, float]:
        v = np.asarray(values, float)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return (np.nan, np.nan, np.nan)
        low, high = np.percentile(v, BAND)
        return float(low), float(np.median(v)), float(high)

    def scalars(self) -> dict:
        """The band's numbers for a trial's summary (degrees, per minute, fractions)."""
        out = {"draws": self.draws, "draws_fell_fraction": self.fell_fraction,
               "draws_lost_balance_fraction": self.lost_balance_fraction}
        inside = self.inside_fraction()
        for k, axis in enumerate(("roll", "pitch")):
            low, mid, high = self._range(np.degrees(self.sway[:, k]))
            out.update({f"band_sway_{axis}_deg_low": low, f"band_sway_{axis}_deg_median": mid,
                        f"band_sway_{axis}_deg_high": high,
                        f"recorded_sway_{axis}_deg": float(np.degrees(self.recorded_sway[k])),
                        f"band_recorded_inside_{axis}": float(inside[k])})
        low, mid, high = self._range(self.mii_rate)
        out.update(band_mii_per_min_low=low, band_mii_per_min_median=mid, band_mii_per_min_high=high)
        return out

    def series(self) -> dict:
        """Arrays for a trial's ``.npz`` (``band_*``)."""
        return {"band_time": self.time, "band_low": self.low, "band_median": self.median, "band_high": self.high,
                "band_low_inertial": self.low_inertial, "band_high_inertial": self.high_inertial,
                "band_fell": self.fell, "band_beyond_feet": self.beyond_feet, "band_sway": self.sway, "band_mii_per_min": self.mii_rate}


def trial_band(response: TrialResponse, processed, distribution: GainDistribution, *, pivot=(0.0, 0.0),
               support=None, threads: int | None = None) -> TrialBand:
    """``response``'s trial predicted with each of ``distribution``'s draws (module docstring).

    ``processed``: the trial's ``ProcessedTrial`` (its motion capture gives the base of support of the
    MIIs and of :attr:`TrialBand.beyond_feet`; None: Winter's feet for the model's stature,
    ``BaseOfSupportRectangle.for_stature``); ``pivot``: m, (forward, left), the subject's identified mean posture (every
    draw stands there, as the point estimate does); ``support``: the base of support (default
    :func:`diagrams.studies.mii_criteria.capture_support` of ``processed``); ``threads``: the batch
    engine's threads.
    """
    ship, params, initial, rate = prediction_inputs(response, pivot=pivot)
    specs = [TrialSpec(ship_motion=ship, params=params, controller=c, initial_state=initial, output_rate=rate)
             for c in distribution.controllers()]
    results = simulate_batch(specs, threads=threads)
    if support is None:
        support = (capture_support(processed) if processed is not None else
                   BaseOfSupportRectangle.for_stature(params.stature()))
    offset = np.asarray(pivot, float)
    frames = np.flatnonzero(response.valid)
    t0 = float(response.time[frames[0]])
    span = float(response.time[frames[-1]] - t0)
    count = len(results)
    fell = np.array([r.fell for r in results])
    beyond = np.zeros(count, bool)
    sway = np.full((count, 2), np.nan)
    mii = np.full(count, np.nan)
    standing = []
    for d, result in enumerate(results):
        if result.fell:
            continue
        person, inertial = com_angles_from_deck_point(result, pivot)
        inside, angles = at_response_frames(response, result, person)
        standing.append((inside, angles, at_response_frames(response, result, inertial)[1]))
        sway[d] = angles.std(axis=0)
        beyond[d] = bool(np.any(support.margin(result.com_position[:, :2] + offset)[0] > 0))
        if span > 0:
            events = predicted_mii_events(result, support, start=t0, offset=offset)
            mii[d] = 60.0 * len(events) / span
    if standing:
        common = min(len(inside) for inside, _, _ in standing)
        inside = standing[0][0][:common]
        stack = np.stack([angles[:common] for _, angles, _ in standing])  # (S, K, 2)
        low, median, high = (np.percentile(stack, q, axis=0) for q in (BAND[0], 50.0, BAND[1]))
        inertial = np.stack([a[:common] for _, _, a in standing])
        low_i, high_i = (np.percentile(inertial, q, axis=0) for q in BAND)
        time = response.time[inside] - t0
        recorded = response.com_angles[inside]
    else:
        time, low, median, high, recorded, low_i, high_i = (np.zeros(0),) + tuple(np.zeros((0, 2)) for _ in range(6))
    rec = response.com_angles[frames]
    return TrialBand(trial=response.name, fell=fell, beyond_feet=beyond, sway=sway, mii_rate=mii, time=time, low=low,
                     median=median, high=high, recorded=recorded, recorded_sway=rec.std(axis=0), low_inertial=low_i,
                     high_inertial=high_i)


@dataclass(frozen=True, kw_only=True)
class UprightStability:
    """The draws' closed loops at the upright posture (:func:`upright_stability`), real parts in 1/s."""

    largest_real: np.ndarray  # (D,) each draw's largest eigenvalue real part

    @property
    def stable_fraction(self) -> float:
        return float(np.mean(self.largest_real < 0.0))

    def scalars(self) -> dict:
        low, mid, high = np.percentile(self.largest_real, (BAND[0], 50.0, BAND[1]))
        return {"draws_stable_fraction": self.stable_fraction, "band_largest_real_low": float(low),
                "band_largest_real_median": float(mid), "band_largest_real_high": float(high)}


def gain_matrices(params: PendulumParameters, law: SensoryControllerParameters) -> np.ndarray:
    """(5, n, n) state matrices at the upright posture on a level, still deck: no feedback, then the
    increments of unit k1, unit k2, unit k1 rf and unit k2 rf (module docstring: the closed loop is
    linear in them)."""
    n = params.num_free
    x0, ship = np.zeros(2 * n), np.zeros(12)
    unit = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0)]
    A = [linearize_closed_loop(params, law.replace(roll_gain=k1, pitch_gain=k2, rate_factor=rf), x0, ship)
         for k1, k2, rf in unit]
    base = A[0]
    gain1, gain2 = A[1] - base, A[2] - base
    return np.stack((base, gain1, gain2, A[3] - base - gain1, A[4] - base - gain2))


def upright_stability(params: PendulumParameters, distribution: GainDistribution) -> UprightStability:
    """Each draw's closed loop at the upright posture, its eigenvalues' largest real part (module docstring)."""
    parts = gain_matrices(params, distribution.law)
    k1, k2, rf = distribution.values.T
    weights = np.column_stack((np.ones_like(k1), k1, k2, k1 * rf, k2 * rf))  # (D, 5)
    A = np.einsum("dp,pij->dij", weights, parts)
    return UprightStability(largest_real=np.linalg.eigvals(A).real.max(axis=1))
