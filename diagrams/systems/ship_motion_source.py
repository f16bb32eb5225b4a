"""The ship-motion source: a Drake system that outputs prescribed ship motion at any time.

.. pydrake_system::

    name: ShipMotionSource
    output_ports:
    - ship_motion

Frames and points as in the symbol table of `diagrams.parameters` (0/W
inertial, S the ship, O the deck point where the person stands); M here is
the ship's motion reference point, from which a harmonic motion's deck point
r = p_MO is measured.

Output port
-----------
- ``ship_motion`` (12): the plants' ship-motion input (thesis section 4.4.6,
  ``data_io.ship_motion.SHIP_MOTION_VECTOR_NAMES``)::

      [roll, pitch, yaw                     Bryant XYZ angles of the ship, rad
       omega_x, omega_y, omega_z            w_0S_S, ship angular velocity in the ship frame, rad/s
       alpha_x, alpha_y, alpha_z            d/dt w_0S_S, rad/s^2
       accel_x, accel_y, accel_z]           a_0O_S, inertial acceleration of the deck
                                            point O, ship frame, gravity excluded, m/s^2

  With ``translational_output="specific_force"`` the last three are instead
  what an accelerometer at O reads, ``f = a_0O_S - R_0S^T g_0`` with
  ``g_0 = (0, 0, -gravity)`` (``(0, 0, +gravity)`` for a ship at rest), computed
  from the output's own angles: the input of a plant built with
  ``translational_input="specific_force"``, which adds ``R_0S^T g_0`` back.

No input ports, no state: the output depends on time only.

:class:`ShipMotionSource` ``(motion, translational_output="acceleration",
gravity=data_io.frames.GRAVITY)``; ``translational_output`` is
``"acceleration"`` or ``"specific_force"`` (`TRANSLATIONAL_OUTPUTS`; anything
else is a ValueError), ``gravity`` (m/s^2) is used only for the specific force.
``sample(times)`` gives the float output at many times at once, (N, 12),
vectorised (what `diagrams.sea_trial` logs). Two ways to build it:

- From a :class:`data_io.ship_motion.ShipMotion` (a recording, a seakeeping
  output, a generated realisation): every one of the 12 channels is
  interpolated from its own samples by a not-a-knot cubic spline (scipy's
  ``CubicSpline``; C2, so an error-controlled integrator sees a smooth input,
  unlike piecewise-linear interpolation whose kinks force step rejections).
  The spline passes through every sample. The derivatives are *not* re-derived
  from the angles: the recorded angular velocity, angular acceleration and
  acceleration are interpolated as they are. Outside the recorded span
  ``[time[0], time[-1]]`` the calc raises :class:`OutsideTimeSpanError`
  naming the time and the span; nothing is extrapolated (a time within
  :data:`ROUND_OFF`, 1 ns, of the span is its end: a summed time's round-off).
- From a :class:`data_io.sea_state.HarmonicMotion`: exact analytic values at
  every time (defined for all t).

Scalar types: ``ShipMotionSource_[float]`` and ``ShipMotionSource_[AutoDiffXd]``
(a ``TemplateSystem``, so a diagram containing it converts with
``ToAutoDiffXd()`` and linearizes). For AutoDiffXd the output's gradient is
``d(output)/dt`` times the gradient of the context's time (zero in
``Linearize``, which does not differentiate with respect to time): the spline's
exact derivative, or the harmonic sum evaluated in AutoDiffXd.

Cost (float, spline): the interval is found by checking the cached previous
interval and its successor, then ``bisect``; the polynomial is one 12 x 4 dot
product (the specific force adds one Bryant matrix, `data_io.kinematics`). The
cached index is only a hint (checked before use), so one source may serve
several contexts. ``benchmarks/sea_state_generation.py`` prints microseconds
per evaluation against a ``TrajectorySource`` of the same data.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from pydrake.autodiffutils import InitializeAutoDiff
from pydrake.common.containers import namedview
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem
from scipy.interpolate import CubicSpline

from data_io.errors import ParameterError
from data_io.frames import GRAVITY, point_acceleration_entries
from data_io.kinematics import (bryant_entries, matrix_transpose_vector_entries, matrix_vector_entries,
                                rate_matrix_derivative_entries, rate_matrix_entries)
from data_io.sea_state import HarmonicMotion
from data_io.ship_motion import SHIP_MOTION_VECTOR_NAMES, ShipMotion

__all__ = [
    "OutsideTimeSpanError",
    "SHIP_MOTION_SIZE",
    "ShipMotionSource",
    "ShipMotionSource_",
    "ShipMotionVector",
    "TRANSLATIONAL_OUTPUTS",
]

SHIP_MOTION_SIZE = 12
#: What the last three outputs are: the deck point's acceleration a_0M_S, or the specific force.
TRANSLATIONAL_OUTPUTS = ("acceleration", "specific_force")
ShipMotionVector = namedview("ShipMotionVector", SHIP_MOTION_VECTOR_NAMES)
"""Named view of the ``ship_motion`` output (``ShipMotionVector(y).roll``)."""


class OutsideTimeSpanError(ValueError):
    """The source was evaluated at a time outside the span of its samples."""


#: s: a time this close outside the recorded span is the span's end, not extrapolation: the round-off of a time
#: that an integrator or a caller summed to the span's end (a minute summed in steps of 1 ms lands 5e-13 s past
#: it); further out is an error. A nanosecond is far below any sample interval of a ship motion.
ROUND_OFF = 1e-9


class _CubicSplineMotion:
    """Piecewise-cubic coefficients of the 12 channels, evaluated by hand."""

    def __init__(self, motion: ShipMotion) -> None:
        if len(motion) < 2:
            raise ParameterError("ShipMotionSource needs at least two samples to interpolate", name="motion",
                                 expected="a ShipMotion of at least two samples")
        spline = CubicSpline(motion.time, motion.as_vector_array(), axis=0, bc_type="not-a-knot")
        # (N-1, 12, 4): y = c0 dt^3 + c1 dt^2 + c2 dt + c3 on [t_i, t_i+1], dt = t - t_i
        self.coefficients = np.ascontiguousarray(np.transpose(spline.c, (1, 2, 0)))
        # (N-1, 12, 3): the derivative, 3 c0 dt^2 + 2 c1 dt + c2
        self.rate_coefficients = np.ascontiguousarray(self.coefficients[:, :, :3] * [3.0, 2.0, 1.0])
        self.knots = motion.time.tolist()
        self.start, self.end = self.knots[0], self.knots[-1]
        self.last = len(self.knots) - 2
        self.index = 0

    def _interval(self, t: float) -> tuple[int, float]:
        if not self.start <= t <= self.end:
            if self.start - ROUND_OFF <= t <= self.end + ROUND_OFF:
                return self._interval(min(max(t, self.start), self.end))
            raise OutsideTimeSpanError(
                f"ShipMotionSource evaluated at t = {t!r} s, outside the recorded span "
                f"[{self.start!r}, {self.end!r}] s; ship motion is not extrapolated"
            )
        knots, i = self.knots, self.index
        if not knots[i] <= t < knots[i + 1]:
            if i < self.last and knots[i + 1] <= t < knots[i + 2]:
                i += 1
            else:
                i = min(bisect.bisect_right(knots, t) - 1, self.last)
            self.index = i
        return i, t - knots[i]

    def value(self, t: float) -> np.ndarray:
        """The 12 channels at t (a new array)."""
        i, dt = self._interval(t)
        dt2 = dt * dt
        return self.coefficients[i].dot(np.array((dt2 * dt, dt2, dt, 1.0)))

    def sample(self, times: np.ndarray) -> np.ndarray:
        """The 12 channels at each of ``times`` (N,), shape (N, 12), vectorised."""
        outside = np.flatnonzero((times < self.start - ROUND_OFF) | (times > self.end + ROUND_OFF))
        if outside.size:
            self._interval(float(times[outside[0]]))  # raises, naming the time and the span
        times = np.clip(times, self.start, self.end)
        knots = np.asarray(self.knots)
        i = np.minimum(np.searchsorted(knots, times, side="right") - 1, self.last)
        dt = times - knots[i]
        dt2 = dt * dt
        powers = np.stack((dt2 * dt, dt2, dt, np.ones_like(dt)), axis=1)
        return np.einsum("nkc,nc->nk", self.coefficients[i], powers)

    def value_and_rate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The 12 channels at t and their time derivatives."""
        i, dt = self._interval(t)
        dt2 = dt * dt
        value = self.coefficients[i].dot(np.array((dt2 * dt, dt2, dt, 1.0)))
        return value, self.rate_coefficients[i].dot(np.array((dt2, dt, 1.0)))


class _AnalyticHarmonicMotion:
    """Exact evaluation of a HarmonicMotion: float, AutoDiffXd, or vectorised over times."""

    def __init__(self, motion: HarmonicMotion) -> None:
        frequency, coefficient = motion.complex_columns
        weights = np.concatenate(
            [coefficient, 1j * frequency[:, None] * coefficient, -(frequency**2)[:, None] * coefficient],
            axis=1,
        )  # (M, 18): DOFs, their rates, their accelerations
        self.frequency = frequency
        self.real, self.imag = weights.real.copy(), weights.imag.copy()
        # (x, y, z) of the deck point in S, m, or None at the ship frame's origin
        self.deck_point = tuple(motion.deck_point.tolist()) if np.any(motion.deck_point != 0) else None

    def value_float(self, t: float, gravity=None) -> np.ndarray:
        """Same as :meth:`value` for a float time, with scalar arithmetic (no array temporaries)."""
        phase = self.frequency * t
        x = (np.cos(phase) @ self.real - np.sin(phase) @ self.imag).tolist()
        return np.array(_channels(x, math.cos, math.sin, self.deck_point, gravity))

    def value(self, t, gravity=None):
        """The 12 channels at t, for float or AutoDiffXd t; with ``gravity``, specific force last."""
        phase = self.frequency * t
        # Re(e^{i w t} W) = cos(w t) Re W - sin(w t) Im W
        x = (np.cos(phase) @ self.real - np.sin(phase) @ self.imag).tolist()
        return np.array(_channels(x, np.cos, np.sin, self.deck_point, gravity))

    def sample(self, times: np.ndarray, gravity=None) -> np.ndarray:
        """(N, 12) at float times (N,), vectorised."""
        phase = np.multiply.outer(times, self.frequency)
        x = np.cos(phase) @ self.real - np.sin(phase) @ self.imag  # (N, 18)
        return np.column_stack(_channels(list(x.T), np.cos, np.sin, self.deck_point, gravity))


def _channels(x, cos, sin, deck_point, gravity):
    """The 12 output channels from the ship's DOFs, their rates and accelerations.

    ``x``: 18 entries (angles, translations, their rates, their second
    derivatives; floats, AutoDiffXd or arrays over times, with the matching
    ``cos`` and ``sin``), the translation in the inertial frame 0.
    ``deck_point``: (x, y, z) of the deck point in S, or None for the origin.
    ``gravity``: None for the acceleration a_0O_S, or g for the specific force.
    """
    r1, r2, r3 = x[0:3]
    d1, d2, d3 = x[6:9]
    c1, c2, c3 = cos(r1), cos(r2), cos(r3)
    s1, s2, s3 = sin(r1), sin(r2), sin(r3)
    # w_0S_S = E theta_dot (inverse of eq. 4.60); alpha = E theta_ddot + E_dot theta_dot
    E = rate_matrix_entries(c2, s2, c3, s3)
    w = matrix_vector_entries(E, d1, d2, d3)
    b1, b2, b3 = matrix_vector_entries(E, *x[12:15])
    e1, e2, e3 = matrix_vector_entries(rate_matrix_derivative_entries(c2, s2, c3, s3, d2, d3), d1, d2, d3)
    alpha = (b1 + e1, b2 + e2, b3 + e3)
    R_0S = bryant_entries(c1, s1, c2, s2, c3, s3)
    a1, a2, a3 = matrix_transpose_vector_entries(R_0S, *x[15:18])  # a_0M_S = R_0S^T a_0M_0
    if deck_point is not None:
        # a_0O = a_0M + alpha x r + w x (w x r)
        a1, a2, a3 = point_acceleration_entries(a1, a2, a3, *alpha, *w, *deck_point)
    if gravity is not None:
        a1, a2, a3 = _specific_force(a1, a2, a3, R_0S, gravity)
    return (r1, r2, r3) + w + alpha + (a1, a2, a3)


def _specific_force(a1, a2, a3, R_0S, gravity):
    """``f = a - R_0S^T g_0`` with ``g_0 = (0, 0, -gravity)``: a plus gravity times R_0S's last row."""
    return a1 + gravity * R_0S[6], a2 + gravity * R_0S[7], a3 + gravity * R_0S[8]


def _with_specific_force(channels, gravity, cos, sin):
    """The 12 channels with the acceleration (last three) replaced by the specific force.

    ``channels``: a sequence of 12 (floats, AutoDiffXd, or arrays over times).
    """
    r1, r2, r3 = channels[0], channels[1], channels[2]
    R_0S = bryant_entries(cos(r1), sin(r1), cos(r2), sin(r2), cos(r3), sin(r3))
    return tuple(channels[:9]) + _specific_force(channels[9], channels[10], channels[11], R_0S, gravity)


@TemplateSystem.define("ShipMotionSource_")
def ShipMotionSource_(T):

    class Impl(LeafSystem_[T]):
        """Outputs ship motion at the context's time; see the module docstring."""

        def _construct(self, motion: ShipMotion | HarmonicMotion, translational_output: str = "acceleration",
                       gravity: float = GRAVITY, converter=None):
            """``translational_output``: ``"acceleration"`` (a_0M_S) or ``"specific_force"``
            (f = a_0M_S - R_0S^T g_0, with ``g_0 = (0, 0, -gravity)``, m/s^2)."""
            LeafSystem_[T].__init__(self, converter)
            if translational_output not in TRANSLATIONAL_OUTPUTS:
                raise ParameterError(f"ShipMotionSource: translational_output must be one of "
                                     f"{TRANSLATIONAL_OUTPUTS}, got {translational_output!r}",
                                     name="translational_output",
                                     expected=" or ".join(map(repr, TRANSLATIONAL_OUTPUTS)))
            if isinstance(motion, ShipMotion):
                self._evaluator = _CubicSplineMotion(motion)
                calc = self._calc_spline_float if T == float else self._calc_spline_autodiff
            elif isinstance(motion, HarmonicMotion):
                self._evaluator = _AnalyticHarmonicMotion(motion)
                calc = self._calc_harmonic_float if T == float else self._calc_harmonic
            else:
                raise TypeError(
                    f"ShipMotionSource needs a ShipMotion or a HarmonicMotion, got {type(motion)!r}"
                )
            self.motion = motion
            self.translational_output = translational_output
            self.gravity = gravity
            # None: the acceleration as it is; a number: convert to specific force with it
            self._specific_force_gravity = gravity if translational_output == "specific_force" else None
            self._output = self.DeclareVectorOutputPort("ship_motion", SHIP_MOTION_SIZE, calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.motion, other.translational_output, other.gravity, converter=converter)

        def get_ship_motion_output_port(self):
            return self._output

        @property
        def time_span(self) -> tuple[float, float]:
            """(start, end) s where the source is defined; (-inf, inf) for harmonics."""
            if isinstance(self.motion, ShipMotion):
                return (float(self.motion.time[0]), float(self.motion.time[-1]))
            return (-np.inf, np.inf)

        def spline_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
            """A recorded motion's spline: knots (K,) s and coefficients (K-1, 12, 4).

            On ``[t_i, t_i+1]`` channel c is ``a0 dt^3 + a1 dt^2 + a2 dt + a3`` with
            ``dt = t - t_i`` and ``(a0, a1, a2, a3) = coefficients[i, c]``; the
            last three channels are the acceleration a_0O_S whatever
            ``translational_output`` is.  Copies; TypeError for a harmonic motion.
            """
            if not isinstance(self._evaluator, _CubicSplineMotion):
                raise TypeError("ShipMotionSource: spline_coefficients needs a recorded ShipMotion")
            return np.array(self._evaluator.knots), self._evaluator.coefficients.copy()

        def sample(self, times) -> np.ndarray:
            """The output at each of ``times`` (N,) s, float, shape (N, 12), vectorised.

            The same values as evaluating the port at each time, to rounding;
            outside the span of a recorded motion it raises `OutsideTimeSpanError`.
            """
            times = np.asarray(times, float).reshape(-1)
            gravity = self._specific_force_gravity
            if isinstance(self._evaluator, _AnalyticHarmonicMotion):
                return self._evaluator.sample(times, gravity)
            values = self._evaluator.sample(times)
            if gravity is None:
                return values
            return np.column_stack(_with_specific_force(list(values.T), gravity, np.cos, np.sin))

        def _calc_spline_float(self, context, output):
            value = self._evaluator.value(context.get_time())
            if self._specific_force_gravity is not None:
                value = np.array(_with_specific_force(value.tolist(), self._specific_force_gravity,
                                                      math.cos, math.sin))
            output.SetFromVector(value)

        def _calc_spline_autodiff(self, context, output):
            t = context.get_time()
            value, rate = self._evaluator.value_and_rate(t.value())
            gradient = t.derivatives()
            result = InitializeAutoDiff(value, np.outer(rate, gradient)).reshape(-1)
            if self._specific_force_gravity is not None:
                result = np.array(_with_specific_force(result.tolist(), self._specific_force_gravity,
                                                       np.cos, np.sin))
            output.SetFromVector(result)

        def _calc_harmonic_float(self, context, output):
            output.SetFromVector(self._evaluator.value_float(context.get_time(), self._specific_force_gravity))

        def _calc_harmonic(self, context, output):
            output.SetFromVector(self._evaluator.value(context.get_time(), self._specific_force_gravity))

    return Impl


ShipMotionSource = ShipMotionSource_[None]
