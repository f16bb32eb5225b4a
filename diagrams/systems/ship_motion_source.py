"""The ship-motion source: a Drake system that outputs prescribed ship motion at any time.

Output port
-----------
- ``ship_motion`` (12): the plants' ship-motion input (thesis section 4.4.6,
  ``data_io.ship_motion.SHIP_MOTION_VECTOR_NAMES``)::

      [roll, pitch, yaw                     Bryant XYZ angles of the ship, rad
       omega_x, omega_y, omega_z            w_0S_S, ship angular velocity in the ship frame, rad/s
       alpha_x, alpha_y, alpha_z            d/dt w_0S_S, rad/s^2
       accel_x, accel_y, accel_z]           a_0P_S, inertial acceleration of the deck
                                            point P, ship frame, gravity excluded, m/s^2

No input ports, no state: the output depends on time only.

Two ways to build it (:class:`ShipMotionSource` ``(motion)``):

- From a :class:`data_io.ship_motion.ShipMotion` (a recording, a seakeeping
  output, a generated realisation): every one of the 12 channels is
  interpolated from its own samples by a not-a-knot cubic spline (scipy's
  ``CubicSpline``; C2, so an error-controlled integrator sees a smooth input,
  unlike piecewise-linear interpolation whose kinks force step rejections).
  The spline passes through every sample. The derivatives are *not* re-derived
  from the angles: the recorded angular velocity, angular acceleration and
  acceleration are interpolated as they are. Outside the recorded span
  ``[time[0], time[-1]]`` the calc raises :class:`OutsideTimeSpanError`
  naming the time and the span; nothing is extrapolated.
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
product. The cached index is only a hint (checked before use), so one
source may serve several contexts. ``benchmarks/sea_state_generation.py`` prints microseconds per
evaluation against a ``TrajectorySource`` of the same data.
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

from data_io.sea_state import HarmonicMotion
from data_io.ship_motion import SHIP_MOTION_VECTOR_NAMES, ShipMotion

__all__ = [
    "OutsideTimeSpanError",
    "SHIP_MOTION_SIZE",
    "ShipMotionSource",
    "ShipMotionSource_",
    "ShipMotionVector",
]

SHIP_MOTION_SIZE = 12
ShipMotionVector = namedview("ShipMotionVector", SHIP_MOTION_VECTOR_NAMES)
"""Named view of the ``ship_motion`` output (``ShipMotionVector(y).roll``)."""


class OutsideTimeSpanError(ValueError):
    """The source was evaluated at a time outside the span of its samples."""


class _CubicSplineMotion:
    """Piecewise-cubic coefficients of the 12 channels, evaluated by hand."""

    def __init__(self, motion: ShipMotion) -> None:
        if len(motion) < 2:
            raise ValueError("ShipMotionSource needs at least two samples to interpolate")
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

    def value_and_rate(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The 12 channels at t and their time derivatives."""
        i, dt = self._interval(t)
        dt2 = dt * dt
        value = self.coefficients[i].dot(np.array((dt2 * dt, dt2, dt, 1.0)))
        return value, self.rate_coefficients[i].dot(np.array((dt2, dt, 1.0)))


class _AnalyticHarmonicMotion:
    """Exact evaluation of a HarmonicMotion at one time, for float or AutoDiffXd."""

    def __init__(self, motion: HarmonicMotion) -> None:
        frequency, coefficient = motion._columns
        weights = np.concatenate(
            [coefficient, 1j * frequency[:, None] * coefficient, -(frequency**2)[:, None] * coefficient],
            axis=1,
        )  # (M, 18): DOFs, their rates, their accelerations
        self.frequency = frequency
        self.real, self.imag = weights.real.copy(), weights.imag.copy()
        self.deck_point = motion.deck_point
        self.moved = bool(np.any(motion.deck_point != 0))

    def value_float(self, t: float) -> np.ndarray:
        """Same as :meth:`value` for a float time, with scalar arithmetic (about 5x faster)."""
        phase = self.frequency * t
        x = (np.cos(phase) @ self.real - np.sin(phase) @ self.imag).tolist()
        r1, r2, r3 = x[0:3]
        d1, d2, d3 = x[6:9]
        e1, e2, e3 = x[12:15]
        a1, a2, a3 = x[15:18]
        c1, c2, c3 = math.cos(r1), math.cos(r2), math.cos(r3)
        s1, s2, s3 = math.sin(r1), math.sin(r2), math.sin(r3)
        # w = E theta_dot; alpha = E theta_ddot + E_dot theta_dot
        w1 = c2 * c3 * d1 + s3 * d2
        w2 = -c2 * s3 * d1 + c3 * d2
        w3 = s2 * d1 + d3
        b1 = c2 * c3 * e1 + s3 * e2 + (-s2 * d2 * c3 - c2 * s3 * d3) * d1 + c3 * d3 * d2
        b2 = -c2 * s3 * e1 + c3 * e2 + (s2 * d2 * s3 - c2 * c3 * d3) * d1 - s3 * d3 * d2
        b3 = s2 * e1 + e3 + c2 * d2 * d1
        # a_S = R_0S^T a_0, R_0S = Rx Ry Rz (columns of R_0S dotted with a_0)
        f1 = c2 * c3 * a1 + (s1 * s2 * c3 + c1 * s3) * a2 + (-c1 * s2 * c3 + s1 * s3) * a3
        f2 = -c2 * s3 * a1 + (-s1 * s2 * s3 + c1 * c3) * a2 + (c1 * s2 * s3 + s1 * c3) * a3
        f3 = s2 * a1 - s1 * c2 * a2 + c1 * c2 * a3
        if self.moved:
            p1, p2, p3 = self.deck_point.tolist()
            # alpha x r + w x (w x r)
            v1, v2, v3 = w2 * p3 - w3 * p2, w3 * p1 - w1 * p3, w1 * p2 - w2 * p1
            f1 += b2 * p3 - b3 * p2 + w2 * v3 - w3 * v2
            f2 += b3 * p1 - b1 * p3 + w3 * v1 - w1 * v3
            f3 += b1 * p2 - b2 * p1 + w1 * v2 - w2 * v1
        return np.array([r1, r2, r3, w1, w2, w3, b1, b2, b3, f1, f2, f3])

    def value(self, t):
        """The 12 channels at t, for float or AutoDiffXd t (numpy arithmetic)."""
        phase = self.frequency * t
        # Re(e^{i w t} W) = cos(w t) Re W - sin(w t) Im W
        x = np.cos(phase) @ self.real - np.sin(phase) @ self.imag
        theta, theta_dot, theta_ddot, translation_ddot = x[0:3], x[6:9], x[12:15], x[15:18]
        c2, c3 = np.cos(theta[1]), np.cos(theta[2])
        s2, s3 = np.sin(theta[1]), np.sin(theta[2])
        d2, d3 = theta_dot[1], theta_dot[2]
        zero = 0.0 * c2
        # w_0S_S = E theta_dot (inverse of eq. 4.60); alpha = E theta_ddot + E_dot theta_dot
        E = np.array([[c2 * c3, s3, zero], [-c2 * s3, c3, zero], [s2, zero, zero + 1.0]])
        E_dot = np.array(
            [
                [-s2 * d2 * c3 - c2 * s3 * d3, c3 * d3, zero],
                [s2 * d2 * s3 - c2 * c3 * d3, -s3 * d3, zero],
                [c2 * d2, zero, zero],
            ]
        )
        omega = E @ theta_dot
        alpha = E @ theta_ddot + E_dot @ theta_dot
        R = _rotation(theta)
        acceleration = R.T @ translation_ddot  # a_0O_S = R_0S^T a_0O_0
        if self.moved:
            r = self.deck_point
            acceleration = acceleration + _cross(alpha, r) + _cross(omega, _cross(omega, r))
        return np.concatenate([theta, omega, alpha, acceleration])


def _rotation(theta) -> np.ndarray:
    """R_0S = Rx Ry Rz (eqs. 4.1-4.4) for float or AutoDiffXd angles."""
    c1, c2, c3 = np.cos(theta[0]), np.cos(theta[1]), np.cos(theta[2])
    s1, s2, s3 = np.sin(theta[0]), np.sin(theta[1]), np.sin(theta[2])
    return np.array(
        [
            [c2 * c3, -c2 * s3, s2],
            [s1 * s2 * c3 + c1 * s3, -s1 * s2 * s3 + c1 * c3, -s1 * c2],
            [-c1 * s2 * c3 + s1 * s3, c1 * s2 * s3 + s1 * c3, c1 * c2],
        ]
    )


def _cross(a, b) -> np.ndarray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@TemplateSystem.define("ShipMotionSource_")
def ShipMotionSource_(T):

    class Impl(LeafSystem_[T]):
        """Outputs ship motion at the context's time; see the module docstring."""

        def _construct(self, motion: ShipMotion | HarmonicMotion, converter=None):
            LeafSystem_[T].__init__(self, converter)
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
            self._output = self.DeclareVectorOutputPort("ship_motion", SHIP_MOTION_SIZE, calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.motion, converter=converter)

        def get_ship_motion_output_port(self):
            return self._output

        @property
        def time_span(self) -> tuple[float, float]:
            """(start, end) s where the source is defined; (-inf, inf) for harmonics."""
            if isinstance(self.motion, ShipMotion):
                return (float(self.motion.time[0]), float(self.motion.time[-1]))
            return (-np.inf, np.inf)

        def _calc_spline_float(self, context, output):
            output.SetFromVector(self._evaluator.value(context.get_time()))

        def _calc_spline_autodiff(self, context, output):
            t = context.get_time()
            value, rate = self._evaluator.value_and_rate(t.value())
            gradient = t.derivatives()
            output.SetFromVector(InitializeAutoDiff(value, np.outer(rate, gradient)).reshape(-1))

        def _calc_harmonic_float(self, context, output):
            output.SetFromVector(self._evaluator.value_float(context.get_time()))

        def _calc_harmonic(self, context, output):
            output.SetFromVector(self._evaluator.value(context.get_time()))

    return Impl


ShipMotionSource = ShipMotionSource_[None]
