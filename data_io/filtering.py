"""Low-pass filtering, numerical differentiation and cutoff selection (thesis section 3.2.1).

Every low-pass filter in the thesis is "a ninth-order zero-phase Butterworth
filter" (section 3.2.1), its cutoff chosen by Winter's residual analysis
(Figure 3.4, reference [51]); derivatives are O(h^4) central differences
(eq. 3.2). This module provides the three, plus the cutoff tables of the
thesis as frozen dataclasses:

- :func:`lowpass` -- zero-phase Butterworth, second-order sections.
- :func:`central_difference` -- five-point O(h^4) first derivative.
- :func:`residual_analysis` -- Winter's residual method, returning a
  :class:`ResidualAnalysis`.
- :data:`SHIP_IMU_CUTOFFS` (Table 3.1), :data:`COM_CUTOFFS` (Table 3.3),
  :data:`LOAD_CELL_CUTOFFS` (Table 3.4), :data:`PENDULUM_LINK_CUTOFFS`
  (Table 5.2). Override any value with :func:`dataclasses.replace`, e.g.
  ``replace(SHIP_IMU_CUTOFFS, roll=0.4)``, and pass the result on.

Units: ``sample_rate`` and cutoffs in Hz, time in s. Arrays are never modified
in place.

Why second-order sections: the transfer-function (``b, a``) form of a
ninth-order Butterworth at a cutoff of 0.4 Hz sampled at 100 Hz
(normalised cutoff 0.008) has, after rounding of its polynomial
coefficients, a pole at |z| = 1.0145: the recursion is unstable and
``filtfilt(b, a, x)`` diverges. At 0.7 Hz its poles are just inside
(|z| = 0.9937) but its pass band is off by 0.3 %. The same design as
cascaded second-order sections (``butter(..., output="sos")`` +
``sosfiltfilt``) is stable and accurate to rounding. See
``tests/test_filtering.py``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from data_io.errors import DataFormatError, ParameterError

__all__ = [
    "BUTTERWORTH_ORDER",
    "COM_CUTOFFS",
    "CenterOfMassCutoffs",
    "LOAD_CELL_CUTOFFS",
    "LoadCellCutoffs",
    "PENDULUM_LINK_CUTOFFS",
    "PendulumLinkCutoffs",
    "ResidualAnalysis",
    "SHIP_IMU_CUTOFFS",
    "ShipImuCutoffs",
    "UNIFORM_TIME_RTOL",
    "central_difference",
    "lowpass",
    "minimum_lowpass_length",
    "residual_analysis",
    "sample_interval",
]

BUTTERWORTH_ORDER = 9  # design order of every low-pass filter, thesis section 3.2.1
MAX_BUTTERWORTH_ORDER = 20  # beyond it the sections' poles crowd |z| = 1 at these cutoffs

UNIFORM_TIME_RTOL = 1e-3
"""Default relative tolerance on sample spacing: a time array counts as uniform
when every step is within ``UNIFORM_TIME_RTOL`` x the mean step of the mean step."""


# ---------------------------------------------------------------------------
# Cutoff tables
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ShipImuCutoffs:
    """Cutoff frequencies for ship motion sensor data, Hz (thesis Table 3.1).

    Axes are the sensor's (the thesis filters before converting AHRS axes to
    model axes, section 3.2.1; a cutoff does not depend on an axis' sign).
    """

    roll: float = 0.5  # Hz, Table 3.1 "Roll Angle"
    pitch: float = 0.7  # Hz, Table 3.1 "Pitch Angle"
    yaw: float = 0.6  # Hz, Table 3.1 "Yaw Angle"
    angular_velocity_x: float = 0.5  # Hz, Table 3.1 "X Ang Velocity"
    angular_velocity_y: float = 0.4  # Hz, Table 3.1 "Y Ang Velocity"
    angular_velocity_z: float = 0.4  # Hz, Table 3.1 "Z Ang Velocity"
    acceleration_x: float = 0.7  # Hz, Table 3.1 "X Acceleration"
    acceleration_y: float = 0.7  # Hz, Table 3.1 "Y Acceleration"
    acceleration_z: float = 0.7  # Hz, Table 3.1 "Z Acceleration"
    # Table 3.1 gives no cutoff for the angular accelerations obtained by
    # differentiating the filtered angular velocities (eq. 3.2). The rule of
    # this package, in process_ahrs and fill_derivatives alike: every derivative
    # is low-passed after the differentiation, as the thesis does after each
    # differentiation of the CoM (section 3.3), and an angular acceleration
    # with the angular velocity's cutoffs (fill_derivatives has no separate
    # angular-acceleration cutoffs; here they default to the same values).
    angular_acceleration_x: float = 0.5  # Hz, assumed = angular_velocity_x
    angular_acceleration_y: float = 0.4  # Hz, assumed = angular_velocity_y
    angular_acceleration_z: float = 0.4  # Hz, assumed = angular_velocity_z

    @property
    def angles(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) cutoffs, Hz."""
        return (self.roll, self.pitch, self.yaw)

    @property
    def angular_velocity(self) -> tuple[float, float, float]:
        """(x, y, z) angular velocity cutoffs, Hz."""
        return (self.angular_velocity_x, self.angular_velocity_y, self.angular_velocity_z)

    @property
    def angular_acceleration(self) -> tuple[float, float, float]:
        """(x, y, z) angular acceleration cutoffs, Hz."""
        return (
            self.angular_acceleration_x,
            self.angular_acceleration_y,
            self.angular_acceleration_z,
        )

    @property
    def acceleration(self) -> tuple[float, float, float]:
        """(x, y, z) translational acceleration cutoffs, Hz."""
        return (self.acceleration_x, self.acceleration_y, self.acceleration_z)


@dataclass(frozen=True)
class CenterOfMassCutoffs:
    """Cutoffs for ankle and whole-body CoM kinematics from motion capture, Hz.

    Thesis Table 3.3 (section 3.3; its caption, "Body segment proximal
    distances and mass fractions", is a copy of Table 3.2's: the table holds
    these cutoffs). Positions are filtered, differentiated (eq. 3.2), and
    each derivative filtered again.
    """

    position: float = 0.4  # Hz, Table 3.3 "XYZ Positions" (also the text, section 3.3)
    velocity_x: float = 0.5  # Hz, Table 3.3
    velocity_y: float = 0.9  # Hz, Table 3.3
    velocity_z: float = 0.5  # Hz, Table 3.3
    acceleration_x: float = 0.6  # Hz, Table 3.3
    acceleration_y: float = 2.0  # Hz, Table 3.3
    acceleration_z: float = 0.5  # Hz, Table 3.3

    @property
    def velocity(self) -> tuple[float, float, float]:
        """(x, y, z) velocity cutoffs, Hz."""
        return (self.velocity_x, self.velocity_y, self.velocity_z)

    @property
    def acceleration(self) -> tuple[float, float, float]:
        """(x, y, z) acceleration cutoffs, Hz."""
        return (self.acceleration_x, self.acceleration_y, self.acceleration_z)


@dataclass(frozen=True)
class LoadCellCutoffs:
    """Cutoffs for the load cell forces and moments, Hz (thesis Table 3.4).

    Axes are the load cell's own (the thesis filters, then rotates by 135 deg
    about Z, eqs. 3.14-3.15).
    """

    force_x: float = 2.0  # Hz, Table 3.4
    force_y: float = 2.4  # Hz, Table 3.4
    force_z: float = 2.2  # Hz, Table 3.4
    moment_x: float = 2.6  # Hz, Table 3.4
    moment_y: float = 2.7  # Hz, Table 3.4
    moment_z: float = 3.0  # Hz, Table 3.4

    @property
    def force(self) -> tuple[float, float, float]:
        """(x, y, z) force cutoffs, Hz."""
        return (self.force_x, self.force_y, self.force_z)

    @property
    def moment(self) -> tuple[float, float, float]:
        """(x, y, z) moment cutoffs, Hz."""
        return (self.moment_x, self.moment_y, self.moment_z)


@dataclass(frozen=True)
class PendulumLinkCutoffs:
    """Cutoffs for one inverted-pendulum link's kinematics at 30 Hz, Hz (thesis Table 5.2).

    ``position`` is the link CoM (X, Y, Z); ``angular_velocity`` and
    ``angular_acceleration`` are the two Bryant-angle rates (x1, x2) of the
    link (section 5.2).
    """

    position: tuple[float, float, float]  # Hz, Table 5.2 columns X, Y, Z
    angular_velocity: tuple[float, float]  # Hz, Table 5.2 columns x1', x2'
    angular_acceleration: tuple[float, float]  # Hz, Table 5.2 columns x1'', x2''


@dataclass(frozen=True)
class _PendulumCutoffTable:
    """Table 5.2, one :class:`PendulumLinkCutoffs` per link (1 = shank/foot ... 4 = head)."""

    links: tuple[PendulumLinkCutoffs, ...] = field(
        default_factory=lambda: (
            PendulumLinkCutoffs((0.8, 0.8, 1.3), (1.3, 1.5), (1.6, 1.8)),  # Link 1
            PendulumLinkCutoffs((1.2, 1.0, 1.6), (1.7, 1.5), (2.1, 1.8)),  # Link 2
            PendulumLinkCutoffs((1.5, 0.9, 1.3), (1.5, 1.7), (1.5, 1.7)),  # Link 3
            PendulumLinkCutoffs((1.3, 1.0, 1.0), (1.7, 1.8), (1.7, 2.3)),  # Link 4
        )
    )
    sample_rate: float = 30.0  # Hz, Table 5.2 caption

    def __getitem__(self, link: int) -> PendulumLinkCutoffs:
        """Cutoffs of ``link`` numbered as in the thesis, 1..4."""
        if not 1 <= link <= len(self.links):
            raise IndexError(f"links are numbered 1..{len(self.links)}, got {link}")
        return self.links[link - 1]


SHIP_IMU_CUTOFFS = ShipImuCutoffs()
"""Table 3.1 values."""
COM_CUTOFFS = CenterOfMassCutoffs()
"""Table 3.3 values."""
LOAD_CELL_CUTOFFS = LoadCellCutoffs()
"""Table 3.4 values."""
PENDULUM_LINK_CUTOFFS = _PendulumCutoffTable()
"""Table 5.2 values; ``PENDULUM_LINK_CUTOFFS[1]`` is link 1."""


# ---------------------------------------------------------------------------
# Low-pass filter
# ---------------------------------------------------------------------------


def _butter_sos(order: int, cutoff: float, sample_rate: float) -> np.ndarray:
    nyquist = 0.5 * sample_rate
    if not np.isfinite(cutoff) or cutoff <= 0.0:
        raise ParameterError(f"cutoff must be a positive frequency in Hz, got {cutoff!r}", name="cutoff")
    if cutoff >= nyquist:
        raise ParameterError(
            f"cutoff {cutoff} Hz must be below the Nyquist frequency "
            f"{nyquist} Hz (sample rate {sample_rate} Hz)",
            name="cutoff", expected=f"a frequency in (0, {nyquist:g}) Hz",
        )  # fmt: skip
    return signal.butter(order, cutoff, btype="low", output="sos", fs=sample_rate)


def _sosfiltfilt_padlen(sos: np.ndarray) -> int:
    # scipy.signal.sosfiltfilt's default pad length (its docstring).
    n_sections = sos.shape[0]
    zeros_b = int(np.sum(sos[:, 2] == 0))
    zeros_a = int(np.sum(sos[:, 5] == 0))
    return 3 * (2 * n_sections + 1 - min(zeros_b, zeros_a))


def minimum_lowpass_length(order: int = BUTTERWORTH_ORDER) -> int:
    """Fewest samples :func:`lowpass` accepts for a filter of design ``order``."""
    sos = signal.butter(order, 0.25, output="sos")
    return _sosfiltfilt_padlen(sos) + 1


def _check_finite(x: np.ndarray, axis: int, what: str) -> None:
    bad = ~np.isfinite(x)
    if bad.any():
        frame = int(np.argwhere(np.moveaxis(bad, axis, 0))[0][0])
        raise DataFormatError(
            f"{what} contains NaN or infinity", frame=frame, expected="finite samples"
        )


#: End padding of :func:`lowpass`, in periods of the (lowest) cutoff.
END_PAD_PERIODS = 3.0


def lowpass(
    x: np.ndarray,
    sample_rate: float,
    cutoff: float | np.ndarray,
    *,
    order: int = BUTTERWORTH_ORDER,
    axis: int = 0,
) -> np.ndarray:
    """Zero-phase Butterworth low-pass filter (thesis section 3.2.1).

    Designs a digital Butterworth low-pass of ``order`` with its -3 dB point at
    ``cutoff`` (``scipy.signal.butter(order, cutoff, fs=sample_rate,
    output="sos")``) and runs it forward and backward along ``axis``
    (``scipy.signal.sosfiltfilt``, odd extension of the ends over
    ``END_PAD_PERIODS`` periods of the cutoff, or as much as the signal
    allows) so the output has no phase lag and short end transients.

    Effective filter. ``order`` and ``cutoff`` are *design* values, as in the
    thesis' "ninth-order zero-phase Butterworth filter" with the cutoffs of
    Tables 3.1, 3.3, 3.4 and 5.2, which are used here as they are printed.
    The forward-backward pass applies the design twice, so its frequency
    response is the design's squared magnitude,
    ``|H(f)|^2 = 1 / (1 + (f / f_c)^(2 n))`` (for the bilinear design, with
    ``f`` pre-warped): zero phase, a roll-off of order ``2 n`` (18 for
    n = 9, i.e. -360 dB per decade instead of -180), and a gain of 1/2
    (-6 dB), not 1/sqrt(2), at ``cutoff``. Its -3 dB frequency is
    ``(sqrt(2) - 1)^(1 / (2 n)) * cutoff``, 0.952 ``cutoff`` for n = 9.
    No "Winter correction" of the cutoff for the double pass is applied; the
    thesis does not mention one, and its cutoffs were chosen by residual
    analysis (:func:`residual_analysis`) with this same filter.

    Args:
        x: Samples, uniformly spaced along ``axis``. Not modified.
        sample_rate: Samples per second, Hz.
        cutoff: Design cutoff, Hz, ``0 < cutoff < sample_rate / 2``. For a
            2-D ``x`` also a sequence with one cutoff per column (the axis
            other than ``axis``), e.g. ``SHIP_IMU_CUTOFFS.acceleration``.
        order: Butterworth design order (thesis: 9).
        axis: Time axis of ``x``.

    Returns:
        The filtered samples, a new float array of the shape of ``x``.

    Raises:
        ParameterError: cutoff not strictly between 0 and Nyquist, a
            per-column cutoff list of the wrong length, or an ``axis`` that
            ``x`` does not have.
        DataFormatError: ``x`` holds NaN/inf (the frame of the first is
            named) or has too few samples for the filter's end padding
            (see :func:`minimum_lowpass_length`).
    """
    x = np.asarray(x, dtype=float)
    if sample_rate <= 0 or not np.isfinite(sample_rate):
        raise ParameterError(f"sample_rate must be a positive number of Hz, got {sample_rate!r}", name="sample_rate")
    if not (isinstance(order, (int, np.integer)) and 1 <= order <= MAX_BUTTERWORTH_ORDER):
        raise ParameterError(f"order must be a whole number from 1 to {MAX_BUTTERWORTH_ORDER}, got {order!r}",
                             name="order")
    if x.ndim == 0 or not -x.ndim <= axis < x.ndim:
        raise ParameterError(f"axis {axis!r} does not exist in a signal of shape {x.shape}", name="axis",
                             expected=f"an axis of x, from {-max(x.ndim, 1)} to {max(x.ndim, 1) - 1}")
    axis = axis % x.ndim
    cutoffs = np.atleast_1d(np.asarray(cutoff, dtype=float))
    if cutoffs.size > 1 or np.ndim(cutoff) > 0:
        if x.ndim != 2:
            raise ParameterError("a cutoff per column needs a 2-D signal", name="cutoff",
                                 expected=f"one cutoff for a signal of shape {x.shape}")
        other = 1 - axis
        if cutoffs.size != x.shape[other]:
            raise ParameterError(
                f"{cutoffs.size} cutoffs given for {x.shape[other]} columns",
                name="cutoff", expected=f"one cutoff, or {x.shape[other]} (one per column)",
            )  # fmt: skip
    _check_finite(x, axis, "signal")
    sos_list = [_butter_sos(order, float(c), sample_rate) for c in cutoffs]
    padlen = _sosfiltfilt_padlen(sos_list[0])
    n = x.shape[axis]
    if n <= padlen:
        raise DataFormatError(
            f"signal has {n} samples, too short for an order-{order} zero-phase filter",
            field="samples",
            expected=f"more than {padlen} samples",
        )
    # End padding: odd extension over three periods of the lowest cutoff (as much as
    # the signal allows).  scipy's default of a few dozen samples leaves an end
    # transient of the order of the signal itself at these low cutoffs (a 0.1 Hz
    # sine at 100 Hz and 0.5 Hz: 0.91 of its amplitude at the last sample, 6e-5
    # with this pad).
    def pad(c):
        return min(n - 1, max(padlen, int(np.ceil(END_PAD_PERIODS * sample_rate / c))))

    if len(sos_list) == 1:
        return signal.sosfiltfilt(sos_list[0], x, axis=axis, padlen=pad(cutoffs[0]))
    out = np.empty_like(x)
    for column, (sos, c) in enumerate(zip(sos_list, cutoffs)):
        index = (slice(None), column) if axis == 0 else (column, slice(None))
        out[index] = signal.sosfiltfilt(sos, x[index], padlen=pad(c))
    return out


# ---------------------------------------------------------------------------
# Differentiation
# ---------------------------------------------------------------------------


def sample_interval(time: np.ndarray, *, rtol: float = UNIFORM_TIME_RTOL) -> float:
    """Step ``h`` of a uniformly sampled time array, s.

    ``h`` is the mean step ``(t[-1] - t[0]) / (N - 1)``. The array must be
    1-D, finite, strictly increasing and uniform: every step within
    ``rtol * h`` of ``h``.

    Raises:
        DataFormatError: naming the frame of the first offending sample.
    """
    time = np.asarray(time, dtype=float)
    if time.ndim != 1 or time.size < 2:
        raise DataFormatError(
            "time must be a 1-D array of at least two samples",
            field="time",
            expected="shape (N,), N >= 2",
        )
    _check_finite(time, 0, "time")
    steps = np.diff(time)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        raise DataFormatError(
            f"time does not increase: t[{bad[0] + 1}] = {time[bad[0] + 1]:.6g} "
            f"after t[{bad[0]}] = {time[bad[0]]:.6g}",
            frame=int(bad[0] + 1),
            field="time",
            expected="strictly increasing time stamps",
        )
    h = (time[-1] - time[0]) / (time.size - 1)
    deviation = np.abs(steps - h)
    bad = np.flatnonzero(deviation > rtol * h)
    if bad.size:
        k = int(bad[0])
        raise DataFormatError(
            f"time is not uniform: step {steps[k]:.6g} s before this sample, "
            f"mean step {h:.6g} s",
            frame=k + 1,
            field="time",
            expected=f"uniform steps within a relative tolerance of {rtol:g}",
        )
    return float(h)


# Five-point stencils, coefficients over 12 h; all O(h^4).
_CENTRAL = np.array([1.0, -8.0, 0.0, 8.0, -1.0])  # f_{n-2} .. f_{n+2}
_FORWARD_0 = np.array([-25.0, 48.0, -36.0, 16.0, -3.0])  # f_0 .. f_4, derivative at 0
_FORWARD_1 = np.array([-3.0, -10.0, 18.0, -6.0, 1.0])  # f_0 .. f_4, derivative at 1


def central_difference(
    x: np.ndarray,
    dt_or_time: float | np.ndarray,
    *,
    axis: int = 0,
    rtol: float = UNIFORM_TIME_RTOL,
) -> np.ndarray:
    """First time derivative by O(h^4) five-point differences (thesis eq. 3.2).

    Interior samples use the central formula::

        f'_n = (f_{n-2} - 8 f_{n-1} + 8 f_{n+1} - f_{n+2}) / (12 h)

    The thesis prints eq. 3.2 as ``(-f_{n+2} + 8 f_{n+1} - f_{n-1} +
    f_{n-2}) / (12 h)``, without the factor 8 on ``f_{n-1}``; that formula's
    coefficients do not sum to zero, so it gives a constant signal a
    derivative of ``7 f / (12 h)`` and is not even first-order accurate
    (``tests/test_filtering.py``): a typesetting slip. The formula above is
    the standard one of the reference the thesis cites ([52]).

    The two samples at each end use the one-sided five-point formulas, also
    O(h^4)::

        f'_0 = (-25 f_0 + 48 f_1 - 36 f_2 + 16 f_3 - 3 f_4) / (12 h)
        f'_1 = ( -3 f_0 - 10 f_1 + 18 f_2 -  6 f_3 +   f_4) / (12 h)

    and their mirror images (negated) at the far end. Their truncation
    errors, h^4 f^(5) / 5 and h^4 f^(5) / 20, are 6 and 1.5 times the
    central formula's h^4 f^(5) / 30, but the order is 4 everywhere.

    Args:
        x: Samples along ``axis`` (at least 5). Not modified.
        dt_or_time: Sample interval ``h`` in s, or the (N,) sample times;
            a time array must be uniform (:func:`sample_interval`, each step
            within ``rtol`` of the mean step).
        axis: Time axis of ``x``.
        rtol: Relative tolerance on the uniformity of a time array.

    Returns:
        dx/dt, a new float array of the shape of ``x``, in units of x per s.

    Raises:
        DataFormatError: fewer than 5 samples, NaN/inf in ``x``, or a time
            array that is not increasing, not uniform, or of the wrong length.
        ParameterError: a non-positive ``dt``.
    """
    x = np.asarray(x, dtype=float)
    axis = axis % x.ndim
    n = x.shape[axis]
    if np.ndim(dt_or_time) == 0:
        h = float(dt_or_time)
        if not np.isfinite(h) or h <= 0:
            raise ParameterError(f"dt must be a positive number of seconds, got {dt_or_time!r}", name="dt")
    else:
        time = np.asarray(dt_or_time, dtype=float)
        if time.shape != (n,):
            raise DataFormatError(
                f"time has shape {time.shape}, the signal has {n} samples along axis {axis}",
                field="time",
                expected=f"shape ({n},)",
            )
        h = sample_interval(time, rtol=rtol)
    if n < 5:
        raise DataFormatError(
            f"signal has {n} samples, too few for five-point differences",
            field="samples",
            expected="at least 5 samples",
        )
    _check_finite(x, axis, "signal")
    f = np.moveaxis(x, axis, 0)
    d = np.empty_like(f)
    # eq. (3.2), corrected: interior points
    d[2:-2] = (f[:-4] - 8.0 * f[1:-3] + 8.0 * f[3:-1] - f[4:]) / (12.0 * h)
    # one-sided O(h^4) formulas at the ends
    head = f[:5]
    tail = f[-5:][::-1]
    d[0] = np.tensordot(_FORWARD_0, head, axes=1) / (12.0 * h)
    d[1] = np.tensordot(_FORWARD_1, head, axes=1) / (12.0 * h)
    d[-1] = -np.tensordot(_FORWARD_0, tail, axes=1) / (12.0 * h)
    d[-2] = -np.tensordot(_FORWARD_1, tail, axes=1) / (12.0 * h)
    return np.moveaxis(d, 0, axis)


# ---------------------------------------------------------------------------
# Winter's residual analysis
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ResidualAnalysis:
    """Result of :func:`residual_analysis` (thesis section 3.2.1, Figure 3.4).

    Attributes:
        cutoff: Chosen cutoff, Hz: where the residual curve comes down to
            ``intercept`` (point B of Figure 3.4), linearly interpolated
            between the two bracketing grid cutoffs.
        cutoffs: (M,) cutoff grid, Hz.
        residual_rms: (M,) RMS of ``x - lowpass(x, fc)`` at each cutoff, units of x.
        intercept: Value at 0 Hz of the straight line fitted to the linear,
            noise-dominated part of the curve (the red line of Figure 3.4),
            units of x: an estimate of the RMS of the noise.
        slope: Slope of that line, units of x per Hz.
        fit_range: (low, high) cutoffs, Hz, of the part the line was fitted to.
    """

    cutoff: float
    cutoffs: np.ndarray
    residual_rms: np.ndarray
    intercept: float
    slope: float
    fit_range: tuple[float, float]


def residual_analysis(
    x: np.ndarray,
    sample_rate: float,
    cutoffs: np.ndarray | None = None,
    *,
    order: int = BUTTERWORTH_ORDER,
    fit_range: tuple[float, float] | None = None,
) -> ResidualAnalysis:
    """Choose a low-pass cutoff by Winter's residual analysis (thesis section 3.2.1).

    The steps of the thesis (Figure 3.4, reference [51]):

    0. For each cutoff fc of a grid, filter with :func:`lowpass` (same
       ``order``) and take the residual RMS, ``sqrt(mean((x - x_fc)^2))``.
    1. Fit a straight line to the linear part of the residual curve at high
       cutoffs, where the residual is mostly noise (the red line), and take
       its value at 0 Hz, ``intercept``.
    2. Go horizontally from the intercept to the residual curve (A to B).
    3. The cutoff of B is the answer: the lowest grid crossing of the curve
       with ``intercept``, linearly interpolated.

    Default grid: 200 cutoffs evenly spaced from ``nyquist / 200`` to
    ``0.8 * nyquist``.

    Default linear part: the upper half of the grid, cutoffs from
    ``(cutoffs[0] + cutoffs[-1]) / 2`` to ``cutoffs[-1]``. For white noise of
    RMS sigma an ideal filter leaves ``sigma * sqrt(1 - fc / nyquist)``; over
    0.4 to 0.8 Nyquist a line through that curve meets 0 Hz about 10 % above
    sigma, so the chosen cutoff leans low, the side the thesis prefers ("it
    is generally better to round down", section 3.2.1). For a signal
    sampled far above its bandwidth, pass a smaller grid (e.g. up to ten
    times the expected cutoff); the line then fits the nearly straight
    beginning of the noise curve and the intercept is close to sigma.

    Args:
        x: (N,) samples, uniformly spaced. Not modified.
        sample_rate: Hz.
        cutoffs: Increasing grid of cutoffs, Hz, all below Nyquist.
        order: Butterworth design order (thesis: 9).
        fit_range: (low, high) in Hz: the cutoffs the line is fitted to.

    Returns:
        A :class:`ResidualAnalysis`.

    Raises:
        ParameterError: a bad grid or fit range, fewer than 2 grid points in the
            fit range, or a residual curve that never reaches the intercept.
        DataFormatError: NaN or too few samples in ``x``.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ParameterError(f"residual analysis needs a 1-D signal, got shape {x.shape}", name="x",
                             expected="a 1-D signal")
    nyquist = 0.5 * sample_rate
    if cutoffs is None:
        cutoffs = np.linspace(nyquist / 200.0, 0.8 * nyquist, 200)
    cutoffs = np.asarray(cutoffs, dtype=float)
    if cutoffs.ndim != 1 or cutoffs.size < 3 or np.any(np.diff(cutoffs) <= 0):
        raise ParameterError("cutoffs must be an increasing 1-D grid of at least 3 values", name="cutoffs",
                             expected="an increasing 1-D grid of at least 3 frequencies in Hz")
    if fit_range is None:
        fit_range = (0.5 * (cutoffs[0] + cutoffs[-1]), cutoffs[-1])
    low, high = float(fit_range[0]), float(fit_range[1])
    in_fit = (cutoffs >= low) & (cutoffs <= high)
    if np.count_nonzero(in_fit) < 2:
        raise ParameterError(f"fit_range {fit_range} holds fewer than 2 grid cutoffs", name="fit_range",
                             expected="a (low, high) range holding at least 2 of the grid's cutoffs")

    residual = np.array(
        [np.sqrt(np.mean((x - lowpass(x, sample_rate, fc, order=order)) ** 2)) for fc in cutoffs]
    )
    # step 1: line through the linear, noise-dominated part
    slope, intercept = np.polyfit(cutoffs[in_fit], residual[in_fit], 1)
    # steps 2-3: first crossing of the residual curve with the intercept
    below = np.flatnonzero(residual <= intercept)
    if below.size == 0 or below[0] == 0:
        raise ParameterError(
            "the residual curve does not cross the fitted intercept inside the "
            "cutoff grid; widen the grid towards lower cutoffs or change fit_range",
            name="cutoffs", expected="a grid reaching cutoffs low enough for the residual to cross the intercept",
        )  # fmt: skip
    k = int(below[0])
    f0, f1 = cutoffs[k - 1], cutoffs[k]
    r0, r1 = residual[k - 1], residual[k]
    cutoff = f0 + (r0 - intercept) / (r0 - r1) * (f1 - f0)
    return ResidualAnalysis(
        cutoff=float(cutoff),
        cutoffs=cutoffs,
        residual_rms=residual,
        intercept=float(intercept),
        slope=float(slope),
        fit_range=(low, high),
    )
