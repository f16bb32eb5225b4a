"""Time synchronisation of sea-trial recordings (thesis sections 2.13.1, 3.2.2, 3.2.3).

Two tools:

- Cross-correlation (:func:`estimate_time_offset`): the offset between two
  recordings of the same quantity (or of the same few channels, jointly) on
  different clocks, with sub-sample resolution, and a rule for when the
  answer is ambiguous (:data:`AMBIGUITY_RATIO`). Used for the NAV/AHRS
  alignment (section 3.2.2, :func:`data_io.instruments.ship_imu.align_to_reference`:
  angles and rates jointly) and the two Seapath units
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
  A stomp is an impulse of tens of milliseconds; the ship's motion, and the
  sway and load shifts it causes, lie below about 1 Hz and in a six-minute
  trial in heavy seas move the foot's load by more than its weight. The
  search is therefore made on the signal high-passed at :data:`STOMP_HIGHPASS`
  (what is left is the sensor's noise and the person's quick movements), and
  its noise floor is that signal's.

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
    "GAP_STEPS",
    "MAX_CORRELATION_SAMPLES",
    "HEAD_IMU_VERTICAL_ACCELERATION",
    "INSOLE_TOTAL_FORCE",
    "LOAD_CELL_VERTICAL_FORCE",
    "PEAK_PROMINENCE",
    "STOMP_HIGHPASS",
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

GAP_STEPS = 1.5
"""A step between two samples longer than 1.5 median steps of a series is a
gap in it (missing or cut samples) for :func:`estimate_time_offset`; the
Seapath reader refuses steps outside 0.5-1.5 intervals as irregular for the
same reason."""

MAX_CORRELATION_SAMPLES = 2_000_000
"""Most samples either series may have on the common grid of :func:`estimate_time_offset`
(checked before resampling): five and a half hours at 100 Hz; the FFT sums take about
0.5 GB at this size. Pass a larger ``step`` for longer series."""

STOMP_SEARCH_DURATION = 30.0
"""s: by default the stomp is searched in the first 30 s of a recording (it was
made at the start of each, section 2.13.1; Figure 3.11 shows it at 7 s)."""

STOMP_HIGHPASS = 2.0
"""Hz: a stomp is searched for in the signal less its :func:`data_io.filtering.lowpass`
at this cutoff (a zero-phase high-pass, so the peak keeps its time). Ship motion
lies below 1 Hz (Table 3.1 keeps 0.4-0.7 Hz of it), and the ninth-order
Butterworth, run forwards and backwards, passes 1 Hz with a gain within
4e-6 of one, so a 300 N swing of the foot's load leaves about 1 mN; a 50-ms
half-sine impact keeps 87 % of its peak, the head's Gaussian jolt of 20 ms
standard deviation 80 %."""


# ---------------------------------------------------------------------------
# Cross-correlation
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class TimeOffset:
    """Result of :func:`estimate_time_offset`.

    Attributes:
        offset: s; ``signal`` at its time t matches ``reference`` at ``t + offset``.
        correlation: Pearson r at the (interpolated) peak; of several channels,
            the mean of theirs.
        lags: (M,) s, the candidate offsets searched (grid of ``step``).
        r: (M,) Pearson r at each candidate offset, over the overlap (of
            several channels, the mean of theirs).
        second_peak_ratio: r of the second-highest distinct peak over the
            highest (0 if there is none).
        ambiguous: ``second_peak_ratio >= ambiguity_ratio``.
        step: s, the common sample interval the correlation was computed on.
        second_peak_offset: s, the candidate offset of that second peak (None
            if there is none).
        channel_correlation: each channel's r at the offset (one entry for
            one channel).
    """

    offset: float
    correlation: float
    lags: np.ndarray
    r: np.ndarray
    second_peak_ratio: float
    ambiguous: bool
    step: float
    second_peak_offset: float | None = None
    channel_correlation: tuple[float, ...] = ()


def _check_series(time, values, name):
    """(N,) time and (N, C) values, checked; ``values`` may be given (N,)."""
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    if time.ndim != 1 or values.ndim not in (1, 2) or values.shape[0] != time.size or time.size < 4 \
            or values.size == 0:
        raise DataFormatError(
            f"{name}: time {time.shape} and values {values.shape} do not match",
            field=name,
            expected="(N,) time and (N,) or (N, C) values, N >= 4",
        )
    for array, what in ((time, "time"), (values, "values")):
        bad = np.flatnonzero(~np.isfinite(array).reshape(time.size, -1).all(axis=1))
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
    return time, values.reshape(time.size, -1)


def _in_gap(time, query):
    """(Q,) bool: ``query`` times strictly inside a step of ``time`` longer than :data:`GAP_STEPS` median steps."""
    steps = np.diff(time)
    long = steps > GAP_STEPS * np.median(steps)
    if not long.any():
        return np.zeros(np.shape(query), dtype=bool)
    k = np.clip(np.searchsorted(time, query, side="right") - 1, 0, steps.size - 1)
    return long[k] & (query > time[k]) & (query < time[k + 1])


def _resample(time, values, step):
    """(K, C) cubic-spline values on ``time[0] + k * step`` within the span, and (K,) bool: not in a gap."""
    count = int(np.floor((time[-1] - time[0]) / step + 1e-9)) + 1
    grid = time[0] + step * np.arange(count)
    return interpolate.CubicSpline(time, values, axis=0)(grid), ~_in_gap(time, grid)


def _parabolic_peak(r, index):
    """Sub-sample position (in samples) and value of the parabola through r[index-1:index+2]."""
    left, centre, right = r[index - 1], r[index], r[index + 1]
    curvature = left - 2.0 * centre + right
    if curvature >= 0:
        return float(index), float(centre)
    delta = 0.5 * (left - right) / curvature
    return index + delta, centre - 0.25 * (left - right) * delta


def _continuous_peak(reference_time, reference, time, values, bracket):
    """Offset in ``bracket`` maximising the channels' mean r between ``values`` (M, C) and the reference
    spline at t + offset; samples whose t + offset falls in a gap of the reference are left out."""
    spline = interpolate.CubicSpline(reference_time, reference, axis=0)
    low, high = bracket
    inside = (time + low >= reference_time[0]) & (time + high <= reference_time[-1])
    inside &= ~_in_gap(reference_time, time + low) & ~_in_gap(reference_time, time + high)
    t, v = time[inside], values[inside] - values[inside].mean(axis=0)

    def negative_r(offset):
        u = spline(t + offset)
        u = u - u.mean(axis=0)
        return -float(np.mean(np.sum(u * v, axis=0) / np.sqrt(np.sum(u * u, axis=0) * np.sum(v * v, axis=0))))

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
    """Clock offset between two recordings of one quantity (or of the same few), by cross-correlation.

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

    Several channels. With (N, C) values, the same C quantities in both (the
    ship's roll, pitch and angular rates, say), r at each lag is the mean of
    the C channels' Pearson r (each over the overlap, with its own mean and
    scale), so the match must hold in every channel at once. A narrow-band
    channel correlates nearly as well one wave period off (the thesis'
    "several correlations of equally large magnitude", section 3.2.2); the
    ship's roll and pitch move at different periods, and their rates weigh
    the higher frequencies, so the other channels outvote it there.

    Gaps. A step of a series longer than :data:`GAP_STEPS` of its median step
    (samples left out, a faulty stretch cut from a recording) is a gap: the
    grid points inside it take no part (a spline across it would be made up),
    and the overlap at a lag counts the samples outside gaps only.

    Args:
        reference_time, reference: (N,) s and (N,) or (N, C) values, the reference clock.
        time, values: (M,) s and values (as ``reference``), the recording to place.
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
        DataFormatError: NaN, non-increasing time, mismatched shapes or
            numbers of channels; no lag with enough overlap, a flat signal
            (naming its channel), or a peak at the edge of the searched lags.
    """
    reference_time, reference = _check_series(reference_time, reference, "reference")
    time, values = _check_series(time, values, "values")
    if reference.shape[1] != values.shape[1]:
        raise DataFormatError(f"reference has {reference.shape[1]} channels and values {values.shape[1]}",
                              field="values", expected="the same channels in both")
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
    a, kept_a = _resample(reference_time, reference, step)
    b, kept_b = _resample(time, values, step)
    # samples in a gap weigh 0: every sum below is over the kept samples that overlap
    weight_a, weight_b = kept_a.astype(float), kept_b.astype(float)
    a = (a - a[kept_a].mean(axis=0)) * weight_a[:, None]
    b = (b - b[kept_b].mean(axis=0)) * weight_b[:, None]

    # sums over the overlap at every lag l: pairs a[n + l], b[n]
    def corr(u, v):
        return signal.correlate(u, v, mode="full", method="fft")

    lags = signal.correlation_lags(a.shape[0], b.shape[0], mode="full")
    count = np.rint(corr(weight_a, weight_b))
    offsets = reference_time[0] - time[0] + lags * step
    valid = count >= min_overlap * min(kept_a.sum(), kept_b.sum()) - 0.5
    valid &= count >= 3
    if max_lag is not None:
        valid &= np.abs(offsets) <= max_lag
    if not valid.any():
        raise DataFormatError("no lag leaves enough overlap between the two recordings", field="time",
                              expected=f"recordings overlapping by at least min_overlap = {min_overlap:g} of the "
                                       "shorter" + ("" if max_lag is None else f" within max_lag = {max_lag:g} s"))
    count, offsets = count[valid], offsets[valid]
    channels = []
    for c in range(a.shape[1]):
        u, v = a[:, c], b[:, c]
        sum_ab = corr(u, v)[valid]
        sum_a, sum_a2 = corr(u, weight_b)[valid], corr(u * u, weight_b)[valid]
        sum_b, sum_b2 = corr(weight_a, v)[valid], corr(weight_a, v * v)[valid]
        variance = (count * sum_a2 - sum_a**2) * (count * sum_b2 - sum_b**2)
        scale = max(float(np.max(np.abs(variance))), np.finfo(float).tiny)
        if np.all(variance <= 1e-12 * scale):
            which = f" (channel {c})" if a.shape[1] > 1 else ""
            raise DataFormatError(f"a signal is constant over the overlap{which}; nothing to correlate",
                                  field="values" if a.shape[1] == 1 else f"channel {c}",
                                  expected="signals that vary over the overlap")
        with np.errstate(invalid="ignore", divide="ignore"):
            r = (count * sum_ab - sum_a * sum_b) / np.sqrt(np.where(variance > 1e-12 * scale, variance, np.nan))
        channels.append(np.where(np.isfinite(r), r, -1.0))
    channels = np.array(channels)
    r = channels.mean(axis=0)

    best = int(np.argmax(r))
    if best == 0 or best == r.size - 1:
        raise DataFormatError(
            f"the correlation peak lies at the edge of the searched offsets "
            f"({offsets[best]:.6g} s); widen max_lag or lower min_overlap",
            field="time", expected="a correlation peak inside the searched offsets",
        )  # fmt: skip
    if interpolation == "parabolic":
        position, peak_r = _parabolic_peak(r, best)
        offset = offsets[0] + position * step
    else:
        offset, peak_r = _continuous_peak(
            reference_time, reference, time, values, (offsets[best - 1], offsets[best + 1])
        )
        position = (offset - offsets[0]) / step
    samples = np.arange(r.size)

    peaks, _ = signal.find_peaks(r, prominence=PEAK_PROMINENCE)
    others = peaks[np.abs(peaks - best) > 1]
    second = int(others[np.argmax(r[others])]) if others.size else None
    second_r = float(r[second]) if second is not None else 0.0
    ratio = second_r / float(r[best]) if r[best] > 0 else 1.0
    return TimeOffset(
        offset=float(offset),
        correlation=float(min(peak_r, 1.0)),
        lags=offsets,
        r=r,
        second_peak_ratio=float(max(ratio, 0.0)),
        ambiguous=bool(ratio >= ambiguity_ratio),
        step=float(step),
        second_peak_offset=None if second is None else float(offsets[second]),
        channel_correlation=tuple(float(min(np.interp(position, samples, rc), 1.0)) for rc in channels),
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
        highpass: Hz, search the signal (after the low-pass and the
            differentiations) less its low-pass at this cutoff, or None for
            the signal itself (:data:`STOMP_HIGHPASS`).
    """

    derivative: int = 0
    polarity: int = 1
    cutoff: float | None = None
    highpass: float | None = STOMP_HIGHPASS


HEAD_IMU_VERTICAL_ACCELERATION = StompSignal(derivative=0, polarity=1)
"""Head IMU Z acceleration (up): a sharp maximum at the stomp (Figure 3.11), on the ship's heave."""
LOAD_CELL_VERTICAL_FORCE = StompSignal(derivative=0, polarity=0)
"""Load cell vertical force: a spike on the foot's load, which the ship's motion swings by hundreds of N;
its sign depends on the cell's axis, so either way."""
INSOLE_TOTAL_FORCE = StompSignal(derivative=0, polarity=1)
"""Summed insole force (compressive, positive): a maximum at the stomp, on the ship-swung load."""
FOOT_HEIGHT = StompSignal(derivative=2, polarity=1, cutoff=6.0)
"""Motion-capture left-foot height (BVH, 30 Hz): the landing's upward acceleration peak."""


@dataclass(frozen=True)
class Stomp:
    """A detected stomp.

    Attributes:
        time: s, on the recording's clock (sub-sample, parabolic peak).
        index: Sample index of the peak.
        height: Peak minus the median of the searched window, in the units
            of the searched signal (after ``derivative`` differentiations
            and the ``highpass``).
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
    exclude: np.ndarray | None = None,
) -> Stomp:
    """Find the foot stomp in a 1-D signal (section 2.13.1, Figure 3.11).

    The searched signal is ``values`` low-passed at ``kind.cutoff``,
    differentiated ``kind.derivative`` times, and high-passed at
    ``kind.highpass`` (the signal less its low-pass: the ship's motion below
    1 Hz removed, module docstring). The stomp is its largest peak (by
    ``kind.polarity``) within ``search_window``, measured from the window's
    median; its time is refined by a parabola through the three samples
    around the peak. A peak lower than ``min_snr`` robust standard deviations
    of the searched signal in the window is not a stomp: with the ship's
    motion removed that floor is the sensor's noise and the person's quick
    movements, which a stomp stands far above (a missing stomp stays an
    error).

    Args:
        values: (N,) samples. Not modified.
        time: (N,) s, uniform (for differentiation and filtering).
        kind: Which signal this is (:data:`HEAD_IMU_VERTICAL_ACCELERATION`,
            :data:`LOAD_CELL_VERTICAL_FORCE`, :data:`INSOLE_TOTAL_FORCE`,
            :data:`FOOT_HEIGHT`, or your own :class:`StompSignal`).
        search_window: (start, stop) s on the recording's clock; default the
            first :data:`STOMP_SEARCH_DURATION` s.
        min_snr: Required peak height in robust standard deviations.
        exclude: (N,) bool or None: samples that cannot be the stomp (a foot
            stepping across the deck lands as hard as a stomp in the motion
            capture; the stomp lifts and drives the foot down in place). They
            count towards the noise floor but are never the peak.

    Raises:
        DataFormatError: bad time or values (non-uniform time; NaN or
            infinity in ``values``, naming the first such frame); no clear
            stomp in the window (also a flat window, or a signal-to-noise
            ratio that is not a number).
        ParameterError: a ``search_window`` holding fewer than 5 samples.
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
    for name, cutoff in (("cutoff", kind.cutoff), ("highpass", kind.highpass)):
        if cutoff is not None:
            check_parameter(cutoff, f"kind.{name}", 0.0, 0.5 / h, "Hz", low_open=True, high_open=True)
    if search_window is not None:
        for k, bound in enumerate(search_window):
            check_parameter(bound, f"search_window[{k}]", -TIME_LIMIT, TIME_LIMIT, "s")
    y = values
    if kind.cutoff is not None:
        y = lowpass(y, 1.0 / h, kind.cutoff)
    for _ in range(kind.derivative):
        y = central_difference(y, h)
    if kind.highpass is not None:
        y = y - lowpass(y, 1.0 / h, kind.highpass)
    if search_window is None:
        search_window = (time[0], time[0] + STOMP_SEARCH_DURATION)
    inside = np.flatnonzero((time >= search_window[0]) & (time <= search_window[1]))
    if inside.size < 5:
        raise ParameterError(f"search window {search_window} s holds fewer than 5 samples", name="search_window",
                             expected="a (start, stop) window in s holding at least 5 samples")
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
    if exclude is not None:
        exclude = np.asarray(exclude, dtype=bool)
        if exclude.shape != time.shape:
            raise DataFormatError(f"exclude {exclude.shape} does not match time {time.shape}", field="exclude",
                                  expected="an (N,) bool array")
        score = np.where(exclude[inside], -np.inf, score)
    k = int(np.argmax(score))
    if noise > 0:
        snr = float(score[k] / noise)
    else:  # a flat window: a peak above it is clear, no peak is no stomp
        snr = np.inf if score[k] > 0 else np.nan
    if not snr >= min_snr:  # NaN (no peak, or an overflow) is a failure too
        raise DataFormatError(
            f"no clear stomp in {search_window} s: the largest peak is {snr:.1f} robust "
            f"standard deviations, below {min_snr}",
            field="values", expected=f"a peak of at least min_snr = {min_snr:g} robust standard deviations",
        )  # fmt: skip
    index = int(inside[k])
    position = float(index)
    if 0 < k < window.size - 1 and np.isfinite(score[k - 1]) and np.isfinite(score[k + 1]):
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

    Raises:
        ParameterError: a stomp time that is not a finite number within +-TIME_LIMIT s, naming it
            (a NaN offset would put a recording nowhere on the clock, silently).
    """

    def seconds(stomp, name):
        return check_parameter(stomp.time if isinstance(stomp, Stomp) else stomp, name, -TIME_LIMIT, TIME_LIMIT,
                               "s")

    reference = seconds(head_imu_stomp, "head_imu_stomp")
    return {name: reference - seconds(stomp, f"stomps[{name!r}]") for name, stomp in stomps.items()}
