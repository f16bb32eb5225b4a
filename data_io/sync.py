"""Time synchronisation of sea-trial recordings (thesis sections 2.13.1, 3.2.2, 3.2.3).

Two tools:

- Cross-correlation (:func:`estimate_time_offset`): the offset between two
  recordings of the same quantity on different clocks, with sub-sample
  resolution, and a rule for when the answer is ambiguous
  (:data:`AMBIGUITY_RATIO`). Used for the NAV/AHRS alignment (section 3.2.2,
  :func:`data_io.instruments.ship_imu.align_to_reference`) and the two Seapath units
  (:mod:`data_io.instruments.seapath`).
- Foot stomps (:func:`detect_stomp`, :func:`offsets_to_ahrs_clock`): at the
  start of each recording the participant stomped the left foot on the load
  cell (section 2.13.1, method 2), a marker in the head IMU's vertical
  acceleration (Figure 3.11, "a clear maximum ... at 7 seconds"), the load
  cell's vertical force, the insoles' summed force and the motion capture's
  left-foot height. The head IMU and the platform AHRS were recorded by the
  same software on one clock (method 3; the stomp does not show in the AHRS),
  so the stomp time in the head IMU is a time on the AHRS clock, and each
  recording's offset to the AHRS clock is the difference of stomp times.

Offset convention everywhere: a sample at time ``t`` on a recording's own clock
happened at ``t + offset`` on the reference clock.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy import interpolate, optimize, signal

from data_io.checks import TIME_LIMIT, check_count, check_finite_in_range, check_parameter
from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import central_difference, lowpass, sample_interval

__all__ = [
    "AMBIGUITY_RATIO",
    "FOOT_HEIGHT",
    "MAX_CORRELATION_SAMPLES",
    "HEAD_IMU_VERTICAL_ACCELERATION",
    "INSOLE_TOTAL_FORCE",
    "LOAD_CELL_VERTICAL_FORCE",
    "PEAK_PROMINENCE",
    "STOMP_SEARCH_DURATION",
    "Stomp",
    "StompSignal",
    "TimeOffset",
    "detect_stomp",
    "estimate_time_offset",
    "offsets_to_ahrs_clock",
]

AMBIGUITY_RATIO = 0.95
"""A cross-correlation is *ambiguous* when its second-highest peak reaches 95 %
of the highest (both Pearson r, the second a distinct local maximum of
prominence at least :data:`PEAK_PROMINENCE`). The thesis (section 3.2.2) found
"several correlations of equally large magnitude" for oscillatory motion and
then used roll instead of pitch; this makes "equally large" a number."""

PEAK_PROMINENCE = 0.05
"""Smallest prominence (in r) of a local maximum counted as a second peak, so
that noise ripples on the main peak's flank are not taken for one."""

MAX_CORRELATION_SAMPLES = 2_000_000
"""Most samples either series may have on the common grid of :func:`estimate_time_offset`
(checked before resampling): five and a half hours at 100 Hz; the FFT sums take about
0.5 GB at this size. Pass a larger ``step`` for longer series."""

STOMP_SEARCH_DURATION = 30.0
"""s: by default the stomp is searched in the first 30 s of a recording (it was
made at the start of each, section 2.13.1; Figure 3.11 shows it at 7 s)."""


# ---------------------------------------------------------------------------
# Cross-correlation
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class TimeOffset:
    """Result of :func:`estimate_time_offset`.

    Attributes:
        offset: s; ``signal`` at its time t matches ``reference`` at ``t + offset``.
        correlation: Pearson r at the (interpolated) peak.
        lags: (M,) s, the candidate offsets searched (grid of ``step``).
        r: (M,) Pearson r at each candidate offset, over the overlap.
        second_peak_ratio: r of the second-highest distinct peak over the
            highest (0 if there is none).
        ambiguous: ``second_peak_ratio >= ambiguity_ratio``.
        step: s, the common sample interval the correlation was computed on.
    """

    offset: float
    correlation: float
    lags: np.ndarray
    r: np.ndarray
    second_peak_ratio: float
    ambiguous: bool
    step: float


def _check_series(time, values, name):
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    if time.ndim != 1 or values.shape != time.shape or time.size < 4:
        raise DataFormatError(
            f"{name}: time {time.shape} and values {values.shape} do not match",
            field=name,
            expected="two (N,) arrays, N >= 4",
        )
    for array, what in ((time, "time"), (values, "values")):
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise DataFormatError(
                f"{name} {what} holds NaN or infinity",
                frame=int(bad[0]),
                field=name,
                expected="finite values",
            )
    check_finite_in_range(time, f"{name} time", -TIME_LIMIT, TIME_LIMIT, "s", where={"field": name})
    bad = np.flatnonzero(np.diff(time) <= 0)
    if bad.size:
        raise DataFormatError(
            f"{name} time does not increase",
            frame=int(bad[0]) + 1,
            field=name,
            expected="strictly increasing time",
        )
    return time, values


def _resample(time, values, step):
    """Cubic-spline values on ``time[0] + k * step`` within the span."""
    count = int(np.floor((time[-1] - time[0]) / step + 1e-9)) + 1
    grid = time[0] + step * np.arange(count)
    return interpolate.CubicSpline(time, values)(grid)


def _parabolic_peak(r, index):
    """Sub-sample position (in samples) and value of the parabola through r[index-1:index+2]."""
    left, centre, right = r[index - 1], r[index], r[index + 1]
    curvature = left - 2.0 * centre + right
    if curvature >= 0:
        return float(index), float(centre)
    delta = 0.5 * (left - right) / curvature
    return index + delta, centre - 0.25 * (left - right) * delta


def _continuous_peak(reference_time, reference, time, values, bracket):
    """Offset in ``bracket`` maximising r between ``values`` and the reference spline at t + offset."""
    spline = interpolate.CubicSpline(reference_time, reference)
    low, high = bracket
    inside = (time + low >= reference_time[0]) & (time + high <= reference_time[-1])
    t, v = time[inside], values[inside] - values[inside].mean()

    def negative_r(offset):
        u = spline(t + offset)
        u = u - u.mean()
        return -float(np.dot(u, v) / np.sqrt(np.dot(u, u) * np.dot(v, v)))

    found = optimize.minimize_scalar(
        negative_r, bounds=bracket, method="bounded", options={"xatol": 1e-6 * (high - low)}
    )
    return float(found.x), -float(found.fun)


def estimate_time_offset(
    reference_time: np.ndarray,
    reference: np.ndarray,
    time: np.ndarray,
    values: np.ndarray,
    *,
    step: float | None = None,
    max_lag: float | None = None,
    min_overlap: float = 0.5,
    interpolation: str = "parabolic",
    ambiguity_ratio: float = AMBIGUITY_RATIO,
) -> TimeOffset:
    """Clock offset between two recordings of one quantity, by cross-correlation.

    Both series are resampled (cubic spline) on grids of a common ``step``
    starting at their own first samples; the Pearson correlation coefficient
    r is computed at every whole-step lag over the samples that overlap
    (with FFT sums, so hours of data are cheap), the largest r is the match
    (the quantities are the same, so the sign of r counts; the thesis'
    "maximum correlation magnitude"), and the offset is refined between grid
    lags either by a parabola through the three r values around the peak
    (``"parabolic"``; cheap, but biased towards the nearest grid lag by up to
    a few per cent of a step for signals near a quarter of the sample rate)
    or by maximising r over a continuous offset within one step either side
    of the peak, the reference being a cubic spline through its samples
    evaluated at the recording's own sample times plus the offset
    (``"spline"``; no resampling of the recording, accurate to the spline's
    interpolation error).

    Args:
        reference_time, reference: (N,) s and values, the reference clock.
        time, values: (M,) s and values, the recording to place.
        step: s, the common sample interval (default: the coarser median step).
        max_lag: s, search offsets within ``+-max_lag`` of 0 only.
        min_overlap: Fraction of the shorter series that must overlap at a
            lag for it to count (1.0: the shorter wholly inside the longer).
        interpolation: ``"parabolic"`` or ``"spline"``.
        ambiguity_ratio: :data:`AMBIGUITY_RATIO` by default.

    Returns:
        A :class:`TimeOffset`; ``values`` at time t match ``reference`` at
        ``t + offset``.

    Raises:
        DataFormatError: NaN, non-increasing time, mismatched shapes.
        ValueError: no lag with enough overlap, a flat signal, or a peak at
            the edge of the searched lags (not located).
    """
    reference_time, reference = _check_series(reference_time, reference, "reference")
    time, values = _check_series(time, values, "values")
    if interpolation not in ("parabolic", "spline"):
        raise ParameterError(f"{interpolation!r}", name="interpolation", expected="'parabolic' or 'spline'")
    check_parameter(min_overlap, "min_overlap", 0.0, 1.0, low_open=True)
    check_parameter(ambiguity_ratio, "ambiguity_ratio", 0.0, 1.0, low_open=True)
    if max_lag is not None:
        check_parameter(max_lag, "max_lag", 0.0, TIME_LIMIT, "s")
    if step is None:
        step = max(float(np.median(np.diff(reference_time))), float(np.median(np.diff(time))))
    step = check_parameter(step, "step", 0.0, TIME_LIMIT, "s", low_open=True)
    for name, t in (("reference", reference_time), ("values", time)):
        count = (t[-1] - t[0]) / step + 1
        check_count(count, f"step (the {name} series resampled at {step:g} s)", MAX_CORRELATION_SAMPLES,
                    limit_name="data_io.sync.MAX_CORRELATION_SAMPLES; pass a larger step")
        if count < 4:
            raise ParameterError(f"{step!r} s leaves the {name} series {int(count)} samples", name="step",
                                 expected="a step that leaves each series at least 4 samples")
    a = _resample(reference_time, reference, step)
    b = _resample(time, values, step)
    a = a - a.mean()
    b = b - b.mean()
    # sums over the overlap at every lag l: pairs a[n + l], b[n]
    ones_a, ones_b = np.ones_like(a), np.ones_like(b)

    def corr(u, v):
        return signal.correlate(u, v, mode="full", method="fft")

    lags = signal.correlation_lags(a.size, b.size, mode="full")
    count = np.rint(corr(ones_a, ones_b))
    sum_ab = corr(a, b)
    sum_a, sum_a2 = corr(a, ones_b), corr(a * a, ones_b)
    sum_b, sum_b2 = corr(ones_a, b), corr(ones_a, b * b)
    offsets = reference_time[0] - time[0] + lags * step
    valid = count >= min_overlap * min(a.size, b.size) - 0.5
    valid &= count >= 3
    if max_lag is not None:
        valid &= np.abs(offsets) <= max_lag
    if not valid.any():
        raise ValueError("no lag leaves enough overlap between the two recordings")
    count, sum_ab, sum_a, sum_a2, sum_b, sum_b2, offsets = (
        x[valid] for x in (count, sum_ab, sum_a, sum_a2, sum_b, sum_b2, offsets)
    )
    variance = (count * sum_a2 - sum_a**2) * (count * sum_b2 - sum_b**2)
    scale = max(float(np.max(np.abs(variance))), np.finfo(float).tiny)
    if np.all(variance <= 1e-12 * scale):
        raise ValueError("a signal is constant over the overlap; nothing to correlate")
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (count * sum_ab - sum_a * sum_b) / np.sqrt(np.where(variance > 1e-12 * scale, variance, np.nan))
    r = np.where(np.isfinite(r), r, -1.0)

    best = int(np.argmax(r))
    if best == 0 or best == r.size - 1:
        raise ValueError(
            f"the correlation peak lies at the edge of the searched offsets "
            f"({offsets[best]:.6g} s); widen max_lag or lower min_overlap"
        )
    if interpolation == "parabolic":
        position, peak_r = _parabolic_peak(r, best)
        offset = offsets[0] + position * step
    elif interpolation == "spline":
        offset, peak_r = _continuous_peak(
            reference_time, reference, time, values, (offsets[best - 1], offsets[best + 1])
        )
    else:
        raise ValueError(f"interpolation must be 'parabolic' or 'spline', got {interpolation!r}")

    peaks, _ = signal.find_peaks(r, prominence=PEAK_PROMINENCE)
    others = peaks[np.abs(peaks - best) > 1]
    second = float(r[others].max()) if others.size else 0.0
    ratio = second / float(r[best]) if r[best] > 0 else 1.0
    return TimeOffset(
        offset=float(offset),
        correlation=float(min(peak_r, 1.0)),
        lags=offsets,
        r=r,
        second_peak_ratio=float(max(ratio, 0.0)),
        ambiguous=bool(ratio >= ambiguity_ratio),
        step=float(step),
    )


# ---------------------------------------------------------------------------
# Foot stomps
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class StompSignal:
    """How a stomp shows in one kind of signal.

    Attributes:
        derivative: Differentiate this many times (O(h^4),
            :func:`data_io.filtering.central_difference`) before searching:
            0 for accelerations and forces, 2 for a position (the impact is
            the foot's largest upward acceleration as it lands).
        polarity: +1: the stomp is the largest value; -1: the smallest;
            0: the largest deviation from the median either way.
        cutoff: Hz, low-pass (:func:`data_io.filtering.lowpass`) before
            differentiating, or None.
    """

    derivative: int = 0
    polarity: int = 1
    cutoff: float | None = None


HEAD_IMU_VERTICAL_ACCELERATION = StompSignal(derivative=0, polarity=1)
"""Head IMU Z acceleration (up): a sharp maximum at the stomp (Figure 3.11)."""
LOAD_CELL_VERTICAL_FORCE = StompSignal(derivative=0, polarity=0)
"""Load cell vertical force: a spike; its sign depends on the cell's axis, so either way."""
INSOLE_TOTAL_FORCE = StompSignal(derivative=0, polarity=1)
"""Summed insole force (compressive, positive): a maximum at the stomp."""
FOOT_HEIGHT = StompSignal(derivative=2, polarity=1, cutoff=6.0)
"""Motion-capture left-foot height (BVH, 30 Hz): the landing's upward acceleration peak."""


@dataclass(frozen=True)
class Stomp:
    """A detected stomp.

    Attributes:
        time: s, on the recording's clock (sub-sample, parabolic peak).
        index: Sample index of the peak.
        height: Peak minus the median of the searched window, in the units
            of the searched signal (after ``derivative`` differentiations).
        snr: ``height`` over the robust noise scale (1.4826 x median
            absolute deviation) of the searched window.
    """

    time: float
    index: int
    height: float
    snr: float


def detect_stomp(
    values: np.ndarray,
    time: np.ndarray,
    *,
    kind: StompSignal = HEAD_IMU_VERTICAL_ACCELERATION,
    search_window: tuple[float, float] | None = None,
    min_snr: float = 8.0,
) -> Stomp:
    """Find the foot stomp in a 1-D signal (section 2.13.1, Figure 3.11).

    The stomp is the largest peak (by ``kind.polarity``) of the signal, or of
    its ``kind.derivative``-th derivative, within ``search_window``, measured
    from the window's median; its time is refined by a parabola through the
    three samples around the peak. A peak lower than ``min_snr`` robust
    standard deviations of the window is not a stomp.

    Args:
        values: (N,) samples. Not modified.
        time: (N,) s, uniform (for differentiation and filtering).
        kind: Which signal this is (:data:`HEAD_IMU_VERTICAL_ACCELERATION`,
            :data:`LOAD_CELL_VERTICAL_FORCE`, :data:`INSOLE_TOTAL_FORCE`,
            :data:`FOOT_HEIGHT`, or your own :class:`StompSignal`).
        search_window: (start, stop) s on the recording's clock; default the
            first :data:`STOMP_SEARCH_DURATION` s.
        min_snr: Required peak height in robust standard deviations.

    Raises:
        DataFormatError: bad time or values (non-uniform time; NaN or
            infinity in ``values``, naming the first such frame).
        ValueError: no clear stomp in the window (also a flat window, or a
            signal-to-noise ratio that is not a number).
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.shape != time.shape or values.ndim != 1:
        raise DataFormatError(
            f"values {values.shape} and time {time.shape} do not match",
            field="values",
            expected="two (N,) arrays",
        )
    h = sample_interval(time)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise DataFormatError(
            f"values[{int(bad[0])}] is {values[bad[0]]:.6g}",
            frame=int(bad[0]),
            field="values",
            expected="finite samples",
        )
    check_parameter(min_snr, "min_snr", 0.0, np.inf, low_open=True, high_open=True)
    if kind.derivative not in (0, 1, 2, 3, 4) or kind.polarity not in (-1, 0, 1):
        raise ParameterError(f"{kind!r}", name="kind", expected="derivative 0..4 and polarity -1, 0 or +1")
    if search_window is not None:
        for k, bound in enumerate(search_window):
            check_parameter(bound, f"search_window[{k}]", -TIME_LIMIT, TIME_LIMIT, "s")
    y = values
    if kind.cutoff is not None:
        y = lowpass(y, 1.0 / h, kind.cutoff)
    for _ in range(kind.derivative):
        y = central_difference(y, h)
    if search_window is None:
        search_window = (time[0], time[0] + STOMP_SEARCH_DURATION)
    inside = np.flatnonzero((time >= search_window[0]) & (time <= search_window[1]))
    if inside.size < 5:
        raise ValueError(f"search window {search_window} s holds fewer than 5 samples")
    window = y[inside]
    baseline = float(np.median(window))
    deviation = window - baseline
    if kind.polarity > 0:
        score = deviation
    elif kind.polarity < 0:
        score = -deviation
    else:
        score = np.abs(deviation)
    noise = 1.4826 * float(np.median(np.abs(deviation)))
    k = int(np.argmax(score))
    if noise > 0:
        snr = float(score[k] / noise)
    else:  # a flat window: a peak above it is clear, no peak is no stomp
        snr = np.inf if score[k] > 0 else np.nan
    if not snr >= min_snr:  # NaN (no peak, or an overflow) is a failure too
        raise ValueError(
            f"no clear stomp in {search_window} s: the largest peak is {snr:.1f} robust "
            f"standard deviations, below {min_snr}"
        )
    index = int(inside[k])
    position = float(index)
    if 0 < k < window.size - 1:
        left, centre, right = score[k - 1], score[k], score[k + 1]
        curvature = left - 2.0 * centre + right
        if curvature < 0:
            position += 0.5 * (left - right) / curvature
    stomp_time = float(np.interp(position, np.arange(time.size), time))
    return Stomp(time=stomp_time, index=index, height=float(deviation[k]), snr=snr)


def offsets_to_ahrs_clock(
    head_imu_stomp: Stomp | float, stomps: Mapping[str, Stomp | float]
) -> dict[str, float]:
    """Each recording's offset to the AHRS clock from stomp times (section 2.13.1).

    The head IMU shares the AHRS clock, so a recording whose stomp is at
    ``t_r`` on its own clock, with the head IMU's stomp at ``t_h``, has
    ``offset = t_h - t_r``: its time ``t`` is AHRS time ``t + offset``.

    Args:
        head_imu_stomp: The head IMU's stomp (or its time, s).
        stomps: Recording name -> its stomp (or its time, s).

    Returns:
        Recording name -> offset, s.
    """

    def seconds(stomp):
        return float(stomp.time if isinstance(stomp, Stomp) else stomp)

    reference = seconds(head_imu_stomp)
    return {name: reference - seconds(stomp) for name, stomp in stomps.items()}
