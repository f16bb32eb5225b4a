"""Ship motion time series: the input that drives every simulation (thesis section 4.4.6).

Frames and conventions (thesis sections 4.2 and 4.3):

- Inertial frame 0: Z up. For generated motion it is the seakeeping frame, which
  moves with the ship's mean velocity (constant, so still inertial) and whose X
  axis is the mean heading.
- Ship frame S (the thesis' frame 1): body-fixed, X forward (bow), Y port, Z up.
- Bryant angles theta = (roll, pitch, yaw) = (theta_1, theta_2, theta_3), XYZ
  body-fixed: ``R_0S = Rx(roll) @ Ry(pitch) @ Rz(yaw)`` (eqs. 4.1-4.4) maps a
  column vector expressed in S to the same vector expressed in 0
  (``v_0 = R_0S v_S``; the thesis writes the same map with row vectors, eq. 4.5).
  Positive roll lifts the port side, positive pitch lowers the bow.
- Bryant-rate relation: ``w_0S_S = E(theta) theta_dot`` with::

      E = [[ c2 c3, s3, 0],
           [-c2 s3, c3, 0],
           [ s2,     0, 1]]      (c2 = cos(pitch), s3 = sin(yaw), ...)

  whose inverse ``theta_dot = E^-1 w_0S_S`` is the thesis' ``T`` (eq. 4.60).
  These formulas are written once, in :mod:`data_io.kinematics`; this module
  re-exports its ``bryant_rate_matrix`` and ``bryant_rate_matrix_derivative``
  and names its ``bryant_rotation`` :func:`rotation_ship_to_inertial`.
- ``angular_acceleration`` is ``d/dt w_0S_S``, which equals the inertial
  angular acceleration expressed in S (the two differ by ``w x w = 0``).
- ``acceleration`` is ``a_0P_S``: the inertial acceleration of the deck point P
  (``deck_point``, ship frame, m) expressed in S, gravity *not* included: the
  thesis' ship-frame translational DOF (section 4.4.7). What an accelerometer
  at P reads is the specific force ``acceleration - R_0S^T g_0`` with
  ``g_0 = (0, 0, -GRAVITY)``: ``(0, 0, +GRAVITY)`` for a ship at rest.

The plants' ship-motion input port uses :meth:`ShipMotion.as_vector_array`'s
layout, named by :data:`SHIP_MOTION_VECTOR_NAMES`.

File format (:meth:`ShipMotion.save_csv`): UTF-8 text; ``#`` comment lines that
state the format, conventions, ``deck_point_m = x, y, z`` and (for files whose
translational columns include gravity) ``gravity_m_s2 = g``; then one header
row of column names with units, then one comma-separated row per sample::

    time_s, roll_rad, pitch_rad, yaw_rad,
    angular_velocity_{x,y,z}_rad_s, angular_acceleration_{x,y,z}_rad_s2,
    acceleration_{x,y,z}_m_s2            (gravity excluded; default)
    or specific_force_{x,y,z}_m_s2       (gravity included, accelerometer reading)

Numbers are written with 17 significant digits, so that save and load round
trip exactly.
"""

from __future__ import annotations

import importlib.resources
import io
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from data_io._files import atomic_write
from data_io.checks import (
    ANGULAR_ACCELERATION_LIMIT,
    ANGULAR_VELOCITY_LIMIT,
    DECK_ACCELERATION_LIMIT,
    DECK_POINT_LIMIT,
    TIME_LIMIT,
    check_finite_in_range,
    parse_decimal,
)
from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import (
    SHIP_IMU_CUTOFFS,
    UNIFORM_TIME_RTOL,
    central_difference,
    lowpass,
    sample_interval,
)
from data_io.frames import GRAVITY, point_acceleration
from data_io.kinematics import bryant_rate_matrix, bryant_rate_matrix_derivative, bryant_rotation

__all__ = [
    "ANGLE_DEGREES_LIMITS",
    "ANGULAR_ACCELERATION_CONSISTENCY_ATOL",
    "ANGULAR_ACCELERATION_SIGN_CHECK_MIN_RMS",
    "ANGULAR_VELOCITY_CONSISTENCY_ATOL",
    "ANGULAR_VELOCITY_SIGN_CHECK_MIN_RMS",
    "CONSISTENCY_RTOL",
    "GRAVITY_FILE_RTOL",
    "GRAVITY_UNIT_CHECK_DURATION",
    "GRAVITY_UNIT_CHECK_RTOL",
    "SHIP_ANGLES",
    "SHIP_ANGULAR_ACCELERATION",
    "SHIP_ANGULAR_VELOCITY",
    "SHIP_MOTION_VECTOR_NAMES",
    "SHIP_TRANSLATIONAL",
    "SIGN_CHECK_CORRELATION",
    "ShipMotion",
    "bryant_rate_matrix",
    "bryant_rate_matrix_derivative",
    "fill_derivatives",
    "load_sample_ship_motion",
    "rotation_ship_to_inertial",
]

GRAVITY_FILE_RTOL = 1e-9  # relative; a file's gravity_m_s2 must be GRAVITY (data_io.frames) to this

SHIP_MOTION_VECTOR_NAMES = (
    "roll", "pitch", "yaw", "omega_x", "omega_y", "omega_z",
    "alpha_x", "alpha_y", "alpha_z", "accel_x", "accel_y", "accel_z",
)  # fmt: skip
"""Names of the 12 entries of the ship-motion vector (plants' input port layout):
angles (rad), angular velocity w_0S_S (rad/s), angular acceleration (rad/s^2),
deck-point acceleration a_0P_S without gravity (m/s^2). Same names as
``diagrams.systems.kane_plant.SHIP_MOTION_NAMES``."""

#: Where each quantity sits in the ship-motion vector (:data:`SHIP_MOTION_VECTOR_NAMES`,
#: :meth:`ShipMotion.as_vector_array`, the plants' input port): ``ship[..., SHIP_ANGLES]``.
SHIP_ANGLES = slice(0, 3)  # rad, Bryant angles theta of R_0S
SHIP_ANGULAR_VELOCITY = slice(3, 6)  # rad/s, w_0S_S
SHIP_ANGULAR_ACCELERATION = slice(6, 9)  # rad/s^2, d/dt w_0S_S
#: m/s^2: the deck point's acceleration a_0P_S (gravity excluded), or the specific force a_0P_S - g_S
#: where a ship-motion input is declared ``"specific_force"`` (`diagrams.systems.ship_motion_source`).
SHIP_TRANSLATIONAL = slice(9, 12)

ANGLE_DEGREES_LIMITS = (np.pi / 2, np.pi / 2, 4 * np.pi)
"""Largest |roll|, |pitch|, |yaw| in rad accepted; larger values can only be degrees.

Pitch must stay inside the Bryant singularity at +-90 deg (eq. 4.60), and a ship
rolled past 90 deg has capsized. Yaw may be unwrapped, so it is allowed two full
turns either way; a heading in degrees (0..360) exceeds that unless it is below
12.6 deg, and is then caught by the angular-velocity consistency check."""

CONSISTENCY_RTOL = 0.25
"""Relative tolerance of the derivative consistency checks on construction.

The RMS (over samples and components) of ``w - E(theta) d(theta)/dt``, with the
angle rates by O(h^4) differences, must not exceed
``CONSISTENCY_RTOL * RMS(w) + ANGULAR_VELOCITY_CONSISTENCY_ATOL``; likewise for
``alpha - dw/dt``. Recorded data pass when angles and rates are low-pass filtered
(thesis Table 3.1: 0.4-0.7 Hz, far above ship motion's 0.05-0.3 Hz, so the
filters' differences stay a few per cent) and the gyro bias is below the absolute
tolerance. Angles in degrees (rates 57 times too large), swapped or sign-flipped
components, or rates in deg/s give residuals of 1 to 57 RMS(w), far above it.
Unfiltered 100 Hz angles fail: their differentiated noise swamps the motion, so
filter first (:func:`fill_derivatives` does). Data sampled too coarsely for
five-point differences (fewer than about 5 samples per period of the motion that
carries the angular velocity) can fail too: O(h^4) differences are 3 % off at
(w h) = 1 and useless at (w h) = 3.

Limit: the absolute tolerances pass any residual below them, whatever its cause.
In calm seas, 0.3 deg motions at 0.1 Hz (RMS(w) about 2.3e-3 rad/s), even a sign
flip of ``w`` and ``alpha`` leaves a residual of 2 RMS(w) = 4.6e-3 rad/s, below
the 5.6e-3 allowed. The sign check (:data:`SIGN_CHECK_CORRELATION`) catches that
case; swapped axes or degrees at such small amplitudes can still pass."""

ANGULAR_VELOCITY_CONSISTENCY_ATOL = 5e-3  # rad/s (0.29 deg/s), gyro-bias scale
ANGULAR_ACCELERATION_CONSISTENCY_ATOL = 5e-3  # rad/s^2

SIGN_CHECK_CORRELATION = -0.5
"""Per axis, the Pearson correlation of ``w`` with ``E(theta) d(theta)/dt`` (and of
``alpha`` with ``dw/dt``) below which the axis' sign is wrong, when both signals'
RMS about their means exceeds :data:`ANGULAR_VELOCITY_SIGN_CHECK_MIN_RMS`
(:data:`ANGULAR_ACCELERATION_SIGN_CHECK_MIN_RMS`). A sign flip gives r = -1 at
any amplitude; independent noise gives r near 0, and a correlation of -0.5
needs an anti-correlated part as large as the rest. The RMS floors keep a ship
at rest (gyro and angle noise only) out of the check."""

ANGULAR_VELOCITY_SIGN_CHECK_MIN_RMS = 1e-3  # rad/s
"""RMS floor of the angular-velocity sign check: about 5 times what is left of
2e-3 rad/s of white gyro noise at 100 Hz after the Table 3.1 filters (2e-4 rad/s),
and below the 2.3e-3 rad/s of 0.3 deg motions at 0.1 Hz."""
ANGULAR_ACCELERATION_SIGN_CHECK_MIN_RMS = 1e-3  # rad/s^2, likewise for alpha

GRAVITY_UNIT_CHECK_RTOL = 0.2
GRAVITY_UNIT_CHECK_DURATION = 1.0  # s
"""The units check of the constructor: a motion of at least ``GRAVITY_UNIT_CHECK_DURATION``
whose mean vertical acceleration (inertial Z, gravity excluded) is within
``GRAVITY_UNIT_CHECK_RTOL`` of +g or -g is refused. A deck that accelerated up (or down)
at g on average for a second would gain 10 m/s of heave velocity; ships heave at a few
m/s at most, so such a mean is gravity left in (an accelerometer's specific force given as
``acceleration``) or gravity removed twice, not a sea."""

_FORMAT_LINE = "# shipbalance ship motion time series, format version 1"
_COLUMNS_GRAVITY_EXCLUDED = (
    "time_s", "roll_rad", "pitch_rad", "yaw_rad",
    "angular_velocity_x_rad_s", "angular_velocity_y_rad_s", "angular_velocity_z_rad_s",
    "angular_acceleration_x_rad_s2", "angular_acceleration_y_rad_s2",
    "angular_acceleration_z_rad_s2",
    "acceleration_x_m_s2", "acceleration_y_m_s2", "acceleration_z_m_s2",
)  # fmt: skip
_COLUMNS_GRAVITY_INCLUDED = _COLUMNS_GRAVITY_EXCLUDED[:10] + (
    "specific_force_x_m_s2", "specific_force_y_m_s2", "specific_force_z_m_s2",
)  # fmt: skip
_SAMPLE_FILE = "sample_ship_motion.csv"


# ---------------------------------------------------------------------------
# Kinematics of Bryant angles (vectorised over samples): `data_io.kinematics`'
# bryant_rate_matrix, bryant_rate_matrix_derivative and this alias
# ---------------------------------------------------------------------------


#: ``R_0S = Rx(roll) Ry(pitch) Rz(yaw)`` (eqs. 4.1-4.4) of angles (..., 3), rad: shape
#: (..., 3, 3); ``R_0S @ v_S`` is ``v`` expressed in 0 (`data_io.kinematics.bryant_rotation`).
rotation_ship_to_inertial = bryant_rotation


def _up_in_ship_frame(angles: np.ndarray) -> np.ndarray:
    """Inertial +Z expressed in S, ``R_0S^T e_z`` (last row of R_0S), shape (N, 3)."""
    return rotation_ship_to_inertial(angles)[..., 2, :]


def _derivative(x: np.ndarray, time: np.ndarray) -> np.ndarray:
    """O(h^4) differences on uniform time; second-order ``np.gradient`` otherwise."""
    try:
        h = sample_interval(time, rtol=UNIFORM_TIME_RTOL)
    except DataFormatError:
        return np.gradient(x, time, axis=0, edge_order=2)
    return central_difference(x, h, axis=0)


# ---------------------------------------------------------------------------
# The time series
# ---------------------------------------------------------------------------


def _as_readonly(value, shape_tail: tuple[int, ...], name: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float, copy=True)
    except (TypeError, ValueError) as error:
        raise DataFormatError(
            f"{name} is not numeric: {error}", field=name, expected="an array of numbers"
        ) from None
    if array.ndim != 1 + len(shape_tail) or array.shape[1:] != shape_tail:
        want = "(N,)" if not shape_tail else f"(N, {', '.join(map(str, shape_tail))})"
        raise DataFormatError(
            f"{name} has shape {array.shape}", field=name, expected=f"shape {want}"
        )
    bad = np.flatnonzero(~np.isfinite(array.reshape(array.shape[0], -1)).all(axis=1))
    if bad.size:
        raise DataFormatError(
            f"{name} holds NaN or infinity", frame=int(bad[0]), field=name,
            expected="finite values",
        )
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class ShipMotion:
    """A ship-motion time series of N samples; conventions in the module docstring.

    Construction copies every array (inputs are never modified), stores it
    read-only and checks it; bad input raises :class:`DataFormatError` naming
    the field and the first offending frame:

    - shapes: ``time`` (N,), the others (N, 3), ``deck_point`` (3,); N >= 1;
    - finite values; strictly increasing time;
    - angles in radians: ``|roll|, |pitch|, |yaw|`` within
      :data:`ANGLE_DEGREES_LIMITS`, and no jump of more than pi/2 between
      consecutive samples (unwrap yaw with ``np.unwrap``);
    - for N >= 5, angular velocity consistent with the angle rates
      (Bryant-rate relation) and angular acceleration with the derivative of
      the angular velocity, within :data:`CONSISTENCY_RTOL`, and on no axis
      anti-correlated with them (:data:`SIGN_CHECK_CORRELATION`).

    Attributes:
        time: (N,) s, strictly increasing.
        angles: (N, 3) rad, Bryant XYZ angles (roll, pitch, yaw) of S in 0.
        angular_velocity: (N, 3) rad/s, ``w_0S_S``, thesis ``x_dot^1``.
        angular_acceleration: (N, 3) rad/s^2, ``d/dt w_0S_S``.
        acceleration: (N, 3) m/s^2, ``a_0P_S`` of the deck point, gravity not
            included, thesis ``x_ddot^1s``.
        deck_point: (3,) m, ``p_SoP_S``: the point ``acceleration`` refers to,
            from the ship frame's origin, in S.
    """

    time: np.ndarray
    angles: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    acceleration: np.ndarray
    deck_point: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        time = _as_readonly(self.time, (), "time")
        n = time.shape[0]
        if n < 1:
            raise DataFormatError("time has no samples", field="time", expected="at least 1 sample")
        object.__setattr__(self, "time", time)
        for name in ("angles", "angular_velocity", "angular_acceleration", "acceleration"):
            array = _as_readonly(getattr(self, name), (3,), name)
            if array.shape[0] != n:
                raise DataFormatError(
                    f"{name} has {array.shape[0]} samples, time has {n}",
                    field=name, expected=f"{n} samples",
                )  # fmt: skip
            object.__setattr__(self, name, array)
        deck_point = np.array(self.deck_point, dtype=float, copy=True)
        if deck_point.shape != (3,) or not np.isfinite(deck_point).all():
            raise DataFormatError(
                f"deck_point is {deck_point!r}", field="deck_point",
                expected="three finite coordinates, m",
            )  # fmt: skip
        check_finite_in_range(deck_point[None], "deck_point", -DECK_POINT_LIMIT, DECK_POINT_LIMIT, "m",
                              where={"field": "deck_point"})
        deck_point.flags.writeable = False
        object.__setattr__(self, "deck_point", deck_point)
        check_finite_in_range(self.time, "time", -TIME_LIMIT, TIME_LIMIT, "s")
        check_finite_in_range(self.acceleration, "acceleration", -DECK_ACCELERATION_LIMIT,
                              DECK_ACCELERATION_LIMIT, "m/s^2")
        self._check_time()
        self._check_angles()
        self._check_gravity_excluded()
        with np.errstate(over="ignore", invalid="ignore"):
            if n >= 5:
                self._check_consistency()  # first: it names degrees and sign errors
            for name, limit, unit in (("angular_velocity", ANGULAR_VELOCITY_LIMIT, "rad/s"),
                                      ("angular_acceleration", ANGULAR_ACCELERATION_LIMIT, "rad/s^2")):
                check_finite_in_range(getattr(self, name), name, -limit, limit, unit)

    # -- checks -------------------------------------------------------------

    def _check_time(self) -> None:
        steps = np.diff(self.time)
        bad = np.flatnonzero(steps <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise DataFormatError(
                f"time does not increase: t[{k}] = {float(self.time[k])!r} s after "
                f"t[{k - 1}] = {float(self.time[k - 1])!r} s",
                frame=k, field="time", expected="strictly increasing time",
            )  # fmt: skip

    def _check_angles(self) -> None:
        for axis, name in enumerate(("roll", "pitch", "yaw")):
            column = self.angles[:, axis]
            limit = ANGLE_DEGREES_LIMITS[axis]
            bad = np.flatnonzero(np.abs(column) >= limit)
            if bad.size:
                k = int(bad[0])
                raise DataFormatError(
                    f"{name} = {float(column[k])!r} can only be in degrees; angles are in radians",
                    frame=k, field=name, expected=f"|{name}| < {limit:.4g} rad",
                )  # fmt: skip
            jumps = np.flatnonzero(np.abs(np.diff(column)) > np.pi / 2)
            if jumps.size:
                k = int(jumps[0]) + 1
                raise DataFormatError(
                    f"{name} jumps from {float(column[k - 1])!r} to {float(column[k])!r} rad between "
                    "two samples (wrapped or degrees?)",
                    frame=k, field=name,
                    expected="continuous angles in radians (np.unwrap a heading)",
                )  # fmt: skip

    def _check_gravity_excluded(self) -> None:
        """Refuse a mean vertical acceleration of about +-g (:data:`GRAVITY_UNIT_CHECK_RTOL`)."""
        if self.time[-1] - self.time[0] < GRAVITY_UNIT_CHECK_DURATION:
            return
        vertical = np.einsum("nj,nj->n", _up_in_ship_frame(self.angles), self.acceleration)  # a . e_z(0)
        mean = float(np.mean(vertical))
        if abs(abs(mean) - GRAVITY) > GRAVITY_UNIT_CHECK_RTOL * GRAVITY:
            return
        if mean > 0:
            what = ("holds the specific force (gravity included, an accelerometer's reading), not the "
                    "acceleration: build it with ShipMotion.from_specific_force, or write the CSV columns "
                    "as specific_force_{x,y,z}_m_s2 with a '# gravity_m_s2 = 9.807' line")
        else:
            what = ("has gravity removed twice (specific force minus g, then minus g again?): give the "
                    "acceleration without gravity, or the specific force to ShipMotion.from_specific_force")
        raise DataFormatError(
            f"acceleration's mean vertical component is {mean:.4g} m/s^2 over "
            f"{self.time[-1] - self.time[0]:.4g} s, about {'+' if mean > 0 else '-'}g: it {what}",
            field="acceleration_z",
            expected="a mean vertical acceleration near 0 (gravity excluded, module docstring)",
        )  # fmt: skip

    def _check_consistency(self) -> None:
        rates = _derivative(self.angles, self.time)
        from_angles = np.einsum("nij,nj->ni", bryant_rate_matrix(self.angles), rates)
        description = "E(theta) d(theta)/dt, the Bryant-rate relation"
        _check_close(
            self.angular_velocity, from_angles, ANGULAR_VELOCITY_CONSISTENCY_ATOL,
            "angular_velocity", description,
        )  # fmt: skip
        _check_sign(
            self.angular_velocity, from_angles, ANGULAR_VELOCITY_SIGN_CHECK_MIN_RMS,
            "angular_velocity", description,
        )  # fmt: skip
        from_velocity = _derivative(self.angular_velocity, self.time)
        _check_close(
            self.angular_acceleration, from_velocity, ANGULAR_ACCELERATION_CONSISTENCY_ATOL,
            "angular_acceleration", "d(angular_velocity)/dt",
        )  # fmt: skip
        _check_sign(
            self.angular_acceleration, from_velocity, ANGULAR_ACCELERATION_SIGN_CHECK_MIN_RMS,
            "angular_acceleration", "d(angular_velocity)/dt",
        )  # fmt: skip

    # -- derived quantities -------------------------------------------------

    def __len__(self) -> int:
        return self.time.shape[0]

    @property
    def specific_force(self) -> np.ndarray:
        """(N, 3) m/s^2, accelerometer reading at the deck point: ``a - R_0S^T g_0``."""
        return self.acceleration + GRAVITY * _up_in_ship_frame(self.angles)

    @classmethod
    def from_specific_force(
        cls,
        time: np.ndarray,
        angles: np.ndarray,
        angular_velocity: np.ndarray,
        angular_acceleration: np.ndarray,
        specific_force: np.ndarray,
        *,
        deck_point: np.ndarray = (0.0, 0.0, 0.0),
        gravity: float = GRAVITY,
    ) -> "ShipMotion":
        """Build from accelerometer readings (gravity included): ``a = f + R_0S^T g_0``.

        ``gravity`` is the magnitude of ``g_0 = (0, 0, -gravity)``, m/s^2.
        """
        angles_array = _as_readonly(angles, (3,), "angles")
        force = _as_readonly(specific_force, (3,), "specific_force")
        if force.shape[0] != angles_array.shape[0]:
            raise DataFormatError(
                f"specific_force has {force.shape[0]} samples, angles have "
                f"{angles_array.shape[0]}",
                field="specific_force", expected=f"{angles_array.shape[0]} samples",
            )  # fmt: skip
        acceleration = force - gravity * _up_in_ship_frame(angles_array)
        return cls(
            time, angles_array, angular_velocity, angular_acceleration, acceleration,
            deck_point=deck_point,
        )  # fmt: skip

    def at_point(self, point: np.ndarray) -> "ShipMotion":
        """The same motion, its acceleration moved to another deck point.

        Rigid ship: ``a_0Q_S = a_0P_S + alpha x r + w x (w x r)`` with
        ``r = p_SoQ_S - p_SoP_S`` (the person stands where the IMU is not).

        Args:
            point: (3,) m, the new deck point ``p_SoQ_S`` in the ship frame.
        """
        point = np.asarray(point, dtype=float)
        if point.shape != (3,) or not np.isfinite(point).all():
            raise ParameterError(f"point must be three finite coordinates, m; got {point!r}", name="point")
        acceleration = point_acceleration(self.acceleration, self.angular_acceleration,
                                          self.angular_velocity, point - self.deck_point)
        return ShipMotion(
            self.time, self.angles, self.angular_velocity, self.angular_acceleration,
            acceleration, deck_point=point,
        )  # fmt: skip

    def as_vector_array(self) -> np.ndarray:
        """(N, 12): [angles, angular_velocity, angular_acceleration, acceleration].

        The layout of the plants' ship-motion input (:data:`SHIP_MOTION_VECTOR_NAMES`).
        """
        return np.hstack(
            [self.angles, self.angular_velocity, self.angular_acceleration, self.acceleration]
        )

    # -- file ---------------------------------------------------------------

    def save_csv(
        self,
        path: str | os.PathLike,
        *,
        include_gravity: bool = False,
        gravity: float = GRAVITY,
        comment: str | None = None,
        float_format: str = "%.17g",
    ) -> None:
        """Write the documented CSV (module docstring), completely or not at all.

        The file goes through :func:`data_io._files.atomic_write`: a temporary
        file beside ``path``, read back with :meth:`load_csv` (a
        ``float_format`` too short to keep time increasing, a comment line that
        would read as a header, is refused with a :class:`DataFormatError`),
        then renamed over ``path``; a symbolic link at ``path`` is refused. A
        failure leaves ``path`` as it was.

        Args:
            path: File to write.
            include_gravity: Write ``specific_force`` columns (accelerometer
                reading, with ``gravity``) instead of ``acceleration``.
            gravity: m/s^2, only with ``include_gravity``. :meth:`load_csv`
                reads back only files written with :data:`GRAVITY` (to a
                relative 1e-9): a ShipMotion holds no gravity of its own, so
                its ``specific_force`` would not be the file's.
            comment: Free text (may span lines) written as ``# note:`` lines.
            float_format: printf format of every number. The default, 17
                significant digits, round trips exactly; a shorter one
                (``"%.9g"``) makes smaller files.
        """
        lines = [
            _FORMAT_LINE,
            "# Ship frame S: X forward (bow), Y port, Z up. Inertial frame 0: Z up.",
            "# Angles: Bryant XYZ (roll, pitch, yaw), rad; R_0S = Rx(roll) Ry(pitch) Rz(yaw).",
            "# Angular velocity (rad/s) and acceleration (rad/s^2): of S in 0, expressed in S.",
        ]
        if include_gravity and abs(gravity - GRAVITY) > GRAVITY_FILE_RTOL * GRAVITY:
            raise ParameterError(f"{gravity!r} m/s^2; load_csv reads back only the package's", name="gravity",
                                 expected=f"{GRAVITY!r} (data_io.frames.GRAVITY)")
        if include_gravity:
            lines.append(
                "# specific_force: accelerometer reading at the deck point, "
                "a_0P_S - R_0S^T (0, 0, -g), m/s^2, expressed in S."
            )
            lines.append(f"# gravity_m_s2 = {gravity!r}")
            translational = self.acceleration + gravity * _up_in_ship_frame(self.angles)
            columns = _COLUMNS_GRAVITY_INCLUDED
        else:
            lines.append(
                "# acceleration: inertial acceleration of the deck point, gravity "
                "excluded, m/s^2, expressed in S."
            )
            translational = self.acceleration
            columns = _COLUMNS_GRAVITY_EXCLUDED
        point = ", ".join(repr(float(x)) for x in self.deck_point)
        lines.append(f"# deck_point_m = {point}")
        if comment:
            lines.extend(f"# note: {text}" for text in comment.splitlines())
        lines.append(",".join(columns))
        data = np.hstack(
            [
                self.time[:, None], self.angles, self.angular_velocity,
                self.angular_acceleration, translational,
            ]
        )  # fmt: skip
        buffer = io.StringIO()
        np.savetxt(buffer, data, fmt=float_format, delimiter=",")
        try:
            text = ("\n".join(lines) + "\n" + buffer.getvalue()).encode("utf-8")
        except UnicodeEncodeError as error:
            raise ParameterError(f"cannot be written as UTF-8 ({error.reason})", name="comment",
                                 expected="text") from None
        atomic_write(path, [text], verify=type(self).load_csv)

    @classmethod
    def load_csv(cls, path: str | os.PathLike) -> "ShipMotion":
        """Read a file written by :meth:`save_csv` (either translational form).

        Blank lines among the data rows (a trailing newline too many) are
        skipped.

        Raises:
            DataFormatError: naming the file, the line and the field of the
                first problem (missing header, unknown columns, a number that
                does not parse, a wrong number of fields, a ``gravity_m_s2``
                other than :data:`GRAVITY`, and every check of the constructor).
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as error:
            raise DataFormatError(
                f"not UTF-8 text: {error}", file=path, expected="a ship-motion CSV"
            ) from None
        lines = text.splitlines()
        if text and not text.endswith(("\n", "\r")):
            raise DataFormatError(
                "the last line has no line end: the file was cut short (its last number may be cut too)",
                file=path, line=len(lines), expected="complete lines, each ending in a line break",
            )  # fmt: skip
        if not lines or lines[0].strip() != _FORMAT_LINE:
            raise DataFormatError(
                "not a ship-motion file", file=path, line=1, expected=repr(_FORMAT_LINE)
            )
        metadata: dict[str, tuple[int, str]] = {}
        header_index = None
        for index, line in enumerate(lines):
            if line.startswith("#"):
                body = line[1:].strip()
                key, sep, value = body.partition("=")
                if sep and " " not in key.strip() and not body.startswith("note:"):
                    if key.strip() in metadata:
                        raise DataFormatError(
                            f"{key.strip()} is given twice (also on line {metadata[key.strip()][0]})",
                            file=path, line=index + 1, field=key.strip(), expected=f"one {key.strip()} line",
                        )  # fmt: skip
                    metadata[key.strip()] = (index + 1, value.strip())
                continue
            header_index = index
            break
        if header_index is None:
            raise DataFormatError(
                "no column header row", file=path, line=len(lines) + 1,
                expected=",".join(_COLUMNS_GRAVITY_EXCLUDED),
            )  # fmt: skip
        names = tuple(name.strip() for name in lines[header_index].split(","))
        if names == _COLUMNS_GRAVITY_EXCLUDED:
            include_gravity = False
        elif names == _COLUMNS_GRAVITY_INCLUDED:
            include_gravity = True
        else:
            expected = _COLUMNS_GRAVITY_EXCLUDED
            k = next(
                (i for i, (a, b) in enumerate(zip(names, expected)) if a != b),
                min(len(names), len(expected)),
            )
            raise DataFormatError(
                f"unexpected column header {lines[header_index]!r}",
                file=path, line=header_index + 1,
                field=names[k] if k < len(names) else "(missing)",
                expected=expected[k] if k < len(expected) else "no more columns",
            )  # fmt: skip
        deck_point = _parse_metadata_floats(metadata, "deck_point_m", 3, path)
        gravity = GRAVITY
        if include_gravity:
            gravity = float(_parse_metadata_floats(metadata, "gravity_m_s2", 1, path)[0])
            if abs(gravity - GRAVITY) > GRAVITY_FILE_RTOL * GRAVITY:
                # ShipMotion keeps no gravity of its own: its specific_force and
                # save_csv(include_gravity=True) would use GRAVITY, not the file's
                raise DataFormatError(
                    f"gravity {gravity!r} m/s^2 differs from the package's {GRAVITY!r}; "
                    "ShipMotion.specific_force and save_csv would not reproduce the "
                    "file's specific force",
                    file=path, line=metadata["gravity_m_s2"][0], field="gravity_m_s2",
                    expected=f"{GRAVITY!r} (data_io.frames.GRAVITY)",
                )  # fmt: skip
        data, row_lines = _parse_rows(lines, header_index + 1, names, path)
        try:
            if include_gravity:
                return cls.from_specific_force(
                    data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10], data[:, 10:13],
                    deck_point=deck_point, gravity=gravity,
                )  # fmt: skip
            return cls(
                data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10], data[:, 10:13],
                deck_point=deck_point,
            )  # fmt: skip
        except DataFormatError as error:
            line = None if error.frame is None else int(row_lines[error.frame])
            raise DataFormatError(
                error.message, file=path, line=line, field=error.field,
                expected=error.expected,
            ) from None  # fmt: skip


def _check_close(actual, reference, atol, field_name, description) -> None:
    residual = actual - reference
    rms_residual = float(np.sqrt(np.mean(residual**2)))
    tolerance = CONSISTENCY_RTOL * float(np.sqrt(np.mean(actual**2))) + atol
    if rms_residual > tolerance:
        worst = int(np.argmax(np.abs(residual).max(axis=1)))
        raise DataFormatError(
            f"{field_name} is inconsistent with {description}: RMS difference "
            f"{rms_residual:.3g} exceeds {tolerance:.3g} (largest at this frame, "
            f"{actual[worst]} vs {reference[worst]}); angles in degrees, a sign or "
            "axis error, or unfiltered angles?",
            frame=worst, field=field_name,
            expected=f"RMS difference <= {CONSISTENCY_RTOL:g} RMS({field_name}) + {atol:g}",
        )  # fmt: skip


def _check_sign(actual, reference, min_rms, field_name, description) -> None:
    """Raise if an axis of ``actual`` is anti-correlated with ``reference``.

    Pearson r per axis below :data:`SIGN_CHECK_CORRELATION`, on axes where both
    signals' RMS about their means exceeds ``min_rms``.
    """
    a = actual - actual.mean(axis=0)
    b = reference - reference.mean(axis=0)
    rms_a = np.sqrt(np.mean(a**2, axis=0))
    rms_b = np.sqrt(np.mean(b**2, axis=0))
    for axis, name in enumerate("xyz"):
        if rms_a[axis] <= min_rms or rms_b[axis] <= min_rms:
            continue  # too little signal to tell a sign from noise
        r = float(np.mean(a[:, axis] * b[:, axis]) / (rms_a[axis] * rms_b[axis]))
        if r < SIGN_CHECK_CORRELATION:
            raise DataFormatError(
                f"{field_name} about axis {name} is anti-correlated with {description} "
                f"(r = {r:.3f}, RMS {rms_a[axis]:.3g} and {rms_b[axis]:.3g}): a sign error "
                f"on axis {name}?",
                field=f"{field_name}_{name}",
                expected=f"a correlation of at least {SIGN_CHECK_CORRELATION:g}",
            )  # fmt: skip


def _parse_metadata_floats(metadata, key, count, path) -> np.ndarray:
    if key not in metadata:
        raise DataFormatError(
            f"header has no '{key} = ...' line", file=path, field=key,
            expected=f"# {key} = " + ", ".join(["<number>"] * count),
        )  # fmt: skip
    line, value = metadata[key]
    parsed = [parse_decimal(x) for x in value.split(",")]
    numbers = np.array([] if None in parsed else parsed, dtype=float)
    if numbers.shape != (count,) or not np.isfinite(numbers).all():
        raise DataFormatError(
            f"could not parse {value!r}", file=path, line=line, field=key,
            expected=f"{count} comma-separated finite numbers",
        )  # fmt: skip
    return numbers


def _parse_rows(lines, first, names, path) -> tuple[np.ndarray, np.ndarray]:
    """The data rows as an (N, 13) array and each row's 1-based line number.

    Blank lines are skipped; on failure the line and field are located.
    """
    row_lines = np.array(
        [index + 1 for index in range(first, len(lines)) if lines[index].strip()], dtype=int
    )
    body = "\n".join(lines[index - 1] for index in row_lines)
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2)
        if data.shape == (row_lines.size, len(names)):
            return data, row_lines
    except ValueError:
        pass
    rows = []
    for number in row_lines:
        fields = lines[number - 1].split(",")
        if len(fields) != len(names):
            raise DataFormatError(
                f"{len(fields)} fields", file=path, line=int(number),
                field=names[min(len(fields), len(names) - 1)],
                expected=f"{len(names)} comma-separated numbers",
            )  # fmt: skip
        row = []
        for name, text in zip(names, fields):
            value = parse_decimal(text)
            if value is None:
                raise DataFormatError(
                    f"could not parse {text.strip()!r}", file=path, line=int(number),
                    field=name, expected="a decimal number",
                )  # fmt: skip
            row.append(value)
        rows.append(row)
    if not rows:
        raise DataFormatError(
            "no data rows", file=path, line=first + 1, expected="at least 2 samples"
        )
    return np.array(rows), row_lines


# ---------------------------------------------------------------------------
# Filling derivatives from angles
# ---------------------------------------------------------------------------


def fill_derivatives(
    time: np.ndarray,
    angles: np.ndarray,
    acceleration: np.ndarray,
    *,
    angular_velocity: np.ndarray | None = None,
    angular_acceleration: np.ndarray | None = None,
    deck_point: np.ndarray = (0.0, 0.0, 0.0),
    angle_cutoffs: tuple[float, float, float] | None = SHIP_IMU_CUTOFFS.angles,
    angular_velocity_cutoffs: tuple[float, float, float] | None = (
        SHIP_IMU_CUTOFFS.angular_velocity
    ),
) -> ShipMotion:
    """A :class:`ShipMotion` whose missing angular derivatives come from the angles.

    Thesis section 3.2.1: the angles are low-passed by the package's zero-phase
    ninth-order Butterworth (:func:`data_io.filtering.lowpass`, Table 3.1
    cutoffs), differentiated by O(h^4) differences
    (:func:`data_io.filtering.central_difference`) and mapped to angular
    velocity by the Bryant-rate relation ``w = E(theta) theta_dot``, low-passed;
    a missing angular acceleration is the O(h^4) derivative of the angular
    velocity (given or derived), low-passed. Each derivative is filtered after
    differentiation with the ``angular_velocity_cutoffs``, the rule stated at
    :class:`data_io.filtering.ShipImuCutoffs` that
    :func:`data_io.instruments.ship_imu.process_ahrs` follows too.

    Given derivatives are used as they are. The returned angles are the
    filtered ones (so that the derivatives are consistent with them).

    Args:
        time: (N,) s, uniform.
        angles: (N, 3) rad.
        acceleration: (N, 3) m/s^2, ``a_0P_S`` without gravity (use
            :meth:`ShipMotion.specific_force` conversions for accelerometer data).
        angular_velocity: (N, 3) rad/s or None to derive.
        angular_acceleration: (N, 3) rad/s^2 or None to derive.
        deck_point: (3,) m.
        angle_cutoffs: Hz, per angle; None to skip filtering (already filtered).
        angular_velocity_cutoffs: Hz, per axis, for the derived angular
            velocity and the derived angular acceleration; None to skip
            filtering both.
    """
    time = _as_readonly(time, (), "time")
    h = sample_interval(time)
    angles = _as_readonly(angles, (3,), "angles")
    if angle_cutoffs is not None:
        angles = lowpass(angles, 1.0 / h, angle_cutoffs)
    if angular_velocity is None:
        rates = central_difference(angles, h)
        angular_velocity = np.einsum("nij,nj->ni", bryant_rate_matrix(angles), rates)
        if angular_velocity_cutoffs is not None:
            angular_velocity = lowpass(angular_velocity, 1.0 / h, angular_velocity_cutoffs)
    if angular_acceleration is None:
        angular_acceleration = central_difference(
            _as_readonly(angular_velocity, (3,), "angular_velocity"), h
        )
        if angular_velocity_cutoffs is not None:
            angular_acceleration = lowpass(angular_acceleration, 1.0 / h, angular_velocity_cutoffs)
    return ShipMotion(
        time, angles, angular_velocity, angular_acceleration, acceleration,
        deck_point=deck_point,
    )  # fmt: skip


def load_sample_ship_motion() -> ShipMotion:
    """The bundled 6-minute, 100 Hz sample (``data_io/data/sample_ship_motion.csv``).

    Generated from a sea state with the generic small-ship RAO
    (:mod:`data_io.sea_state`); its header says which. Roll up to about 10 deg.
    """
    resource = importlib.resources.files("data_io") / "data" / _SAMPLE_FILE
    with importlib.resources.as_file(resource) as path:
        return ShipMotion.load_csv(path)
