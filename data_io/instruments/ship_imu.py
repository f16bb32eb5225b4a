"""Ship IMU processing: the platform AHRS and the NAV sensor (thesis section 3.2).

AHRS (section 3.2.1). The Crossbow AHRS400 on the experimental platform reports,
in its own axes A (X forward, Y starboard, Z down) and units:

- ZYX Euler angles (roll phi, pitch theta, yaw psi) of A relative to the local
  level north-east-down frame N: ``R_NA = Rz(psi) Ry(theta) Rx(phi)`` maps a
  column vector in A to N (aerospace convention);
- angular velocity ``w_NA_A`` (gyros, A axes);
- the accelerometer reading in G, which is the *specific force*
  ``f_A = a_A - g_A`` (inertial acceleration minus gravity, in A). Level and
  still, a Z-down sensor reads ``(0, 0, -1) G``.

:func:`process_ahrs` turns a recording into the package's
:class:`~data_io.ship_motion.ShipMotion` (model axes S: X forward, Y port, Z up;
Bryant XYZ angles), in the thesis' order:

1. Gravity (eq. 3.1). The thesis writes ``R^LG`` for row vectors
   (``r_G = r_L R^LG``, the convention of eq. 4.5); in the column convention
   used here the same matrix maps the other way, ``g_A = R^LG g_N`` with
   ``R^LG = R_NA^T`` ("the transpose of eq. 3.1" of the thesis' text, for row
   vectors). :func:`subtract_gravity` removes the gravity part of the reading,
   ``a_A = f_A + R^LG (0, 0, g)``. Alternatively the reading is kept with
   gravity ("keep" mode) and gravity is removed after the axis change by
   :meth:`ShipMotion.from_specific_force`; the ShipMotion returned holds both
   (``acceleration`` and ``specific_force``).
2. Low-pass filter (:func:`data_io.filtering.lowpass`, ninth order, zero
   phase, Table 3.1 cutoffs). The conversion of G to m/s^2, with
   :data:`G_TO_METRES_PER_SECOND_SQUARED` (standard gravity, 9.80665 m/s^2,
   the definition of the unit G), is made at the boundary,
   :meth:`AhrsRecording.from_sensor_units` (it commutes with the filter). Gravity itself is `data_io.frames.GRAVITY`,
   the thesis' g = 9.807 m/s^2 (list of symbols), also ShipMotion's.
3. Filter angles and angular velocities; differentiate the angular velocity by
   O(h^4) central differences (eq. 3.2, corrected: see
   :func:`data_io.filtering.central_difference`) and filter the result (the
   rule at :class:`data_io.filtering.ShipImuCutoffs`, as in
   :func:`data_io.ship_motion.fill_derivatives`).
4. Axes (eq. 3.3): vectors in S are ``T^AHRS`` times vectors in A,
   ``T^AHRS = diag(1, -1, -1)``. Angles (eq. 3.4): the ship's attitude in
   model axes is ``R_xyz = T^AHRS R_zyx T^AHRS`` (``T`` is its own transpose
   and inverse), which is ``R_0S`` for the inertial frame 0 = (north, west,
   up), or, by default, (mean heading, 90 deg to its left, up), the model's
   seakeeping frame (:func:`zyx_euler_to_bryant`). Bryant angles from it (eq. 3.5) with ``atan2`` for roll and yaw: the
   printed ``asin`` forms return angles in [-90, 90] deg only, so a heading
   of 218 deg (yaw -218 = 142 deg) would come out as 38 deg.

NAV (section 3.2.2). For the first trials the AHRS recorded faulty data, and
the NAV sensor's motion (another clock) stands in for it:
:func:`concatenate_motions` joins consecutive NAV recordings into one series,
:func:`align_to_reference` finds an AHRS recording's offset in it by a joint
cross-correlation of roll, pitch and the angular rates (the thesis used
pitch, and roll where pitch was ambiguous; a joint correlation is ambiguous,
:data:`data_io.sync.AMBIGUITY_RATIO`, far less often), :func:`align_recordings`
does so for every recording of a session and checks that they land in
chronological order (Figure 3.10), and :func:`nav_substitute` cuts the
matching NAV window onto the AHRS clock.

Inputs are never modified.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from data_io.checks import (
    ANGULAR_VELOCITY_LIMIT,
    GRAVITY_LIMIT,
    PITCH_LIMIT,
    ROLL_LIMIT,
    SPECIFIC_FORCE_LIMIT,
    TIME_LIMIT,
    check_finite_in_range,
    check_parameter,
)
from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import (
    SHIP_IMU_CUTOFFS,
    UNIFORM_TIME_RTOL,
    ShipImuCutoffs,
    central_difference,
    lowpass,
    sample_interval,
)
from data_io.frames import GRAVITY
from data_io.ship_motion import ShipMotion, bryant_rate_matrix
from data_io.sync import AMBIGUITY_RATIO, TimeOffset, estimate_time_offset

__all__ = [
    "AhrsRecording",
    "DEGREES",
    "G_TO_METRES_PER_SECOND_SQUARED",
    "HEADING_LIMIT",
    "JOIN_YAW_STEP_TOLERANCE",
    "UNIT_CHECK_RTOL",
    "ALIGNMENT_CHANNELS",
    "NavAlignment",
    "STANDARD_GRAVITY",
    "T_AHRS",
    "align_recordings",
    "align_to_reference",
    "ahrs_rotation_matrix",
    "bryant_from_rotation",
    "concatenate_motions",
    "gravity_in_sensor_axes",
    "mean_heading",
    "nav_substitute",
    "process_ahrs",
    "slice_motion",
    "subtract_gravity",
    "zyx_euler_to_bryant",
]

STANDARD_GRAVITY = 9.80665  # m/s^2, standard acceleration of gravity g_n (3rd CGPM, 1901)
G_TO_METRES_PER_SECOND_SQUARED = STANDARD_GRAVITY
"""m/s^2 per G: the AHRS reports accelerations in units of standard gravity."""

DEGREES = np.pi / 180.0  # rad per degree

JOIN_YAW_STEP_TOLERANCE = 0.5 * DEGREES  # rad
"""Largest unexplained yaw step at a join of :func:`concatenate_motions`.

Over one sample interval the trapezoidal rule predicts yaw from its rates to
well below 0.01 deg for ship motion (error ``h^3/12`` times the third
derivative); recordings processed with ``heading_reference="mean"`` step by the
difference of their mean headings, which this catches when it exceeds 0.5 deg."""

UNIT_CHECK_RTOL = 0.2
"""The accelerometer's units check: a recording whose mean specific-force magnitude is within
20 % of 1 m/s^2 was given in G where m/s^2 is expected (an accelerometer on a ship reads
about 1 G = 9.81 m/s^2 on average, whatever the sea), and one whose mean magnitude in
:meth:`AhrsRecording.from_sensor_units` is within 20 % of 9.81 was given in m/s^2 where G is."""

HEADING_LIMIT = 1e4
"""rad, largest |yaw| (heading, unwrapped): 1,600 turns."""

T_AHRS = np.diag([1.0, -1.0, -1.0])
"""Eq. (3.3): AHRS axes (X fwd, Y starboard, Z down) to model axes (X fwd, Y port, Z up)."""


# ---------------------------------------------------------------------------
# Rotations
# ---------------------------------------------------------------------------


def ahrs_rotation_matrix(euler_zyx: np.ndarray) -> np.ndarray:
    """``R^LG`` of eq. (3.1) for ZYX Euler angles (phi, theta, psi), shape (N, 3, 3).

    As printed in the thesis, with ``theta_x = phi`` (roll), ``theta_y = theta``
    (pitch), ``theta_z = psi`` (yaw). It equals ``R_NA^T`` with
    ``R_NA = Rz(psi) Ry(theta) Rx(phi)``: with column vectors it maps N to A,
    ``v_A = R^LG v_N``; with the thesis' row vectors it maps A to N,
    ``r_N = r_A R^LG`` ("local to global").
    """
    euler = np.asarray(euler_zyx, dtype=float)
    cx, cy, cz = np.cos(euler[..., 0]), np.cos(euler[..., 1]), np.cos(euler[..., 2])
    sx, sy, sz = np.sin(euler[..., 0]), np.sin(euler[..., 1]), np.sin(euler[..., 2])
    R = np.empty(euler.shape[:-1] + (3, 3))
    # eq. (3.1), row by row
    R[..., 0, 0] = cy * cz
    R[..., 0, 1] = cy * sz
    R[..., 0, 2] = -sy
    R[..., 1, 0] = sx * sy * cz - cx * sz
    R[..., 1, 1] = sx * sy * sz + cx * cz
    R[..., 1, 2] = sx * cy
    R[..., 2, 0] = cx * sy * cz + sx * sz
    R[..., 2, 1] = cx * sy * sz - sx * cz
    R[..., 2, 2] = cx * cy
    return R


def gravity_in_sensor_axes(euler_zyx: np.ndarray, *, gravity: float = 1.0) -> np.ndarray:
    """Gravity ``g_A = R^LG (0, 0, gravity)`` in AHRS axes (N down), shape (N, 3).

    ``gravity`` in the unit wanted (1.0: in G).
    """
    # row-vector form of the thesis: g_A = g_N (R^LG)^T, i.e. the third column of R^LG
    return gravity * ahrs_rotation_matrix(euler_zyx)[..., :, 2]


def subtract_gravity(
    specific_force: np.ndarray, euler_zyx: np.ndarray, *, gravity: float = 1.0
) -> np.ndarray:
    """Remove gravity from AHRS accelerometer readings (eq. 3.1), AHRS axes.

    ``a_A = f_A + g_A``: the reading is the specific force ``f = a - g``, so
    adding gravity expressed in the sensor axes leaves the inertial
    acceleration. ``specific_force`` and ``gravity`` in the same unit (G by
    default); returns a new (N, 3) array.
    """
    force = np.asarray(specific_force, dtype=float)
    return force + gravity_in_sensor_axes(euler_zyx, gravity=gravity)


def bryant_from_rotation(R: np.ndarray) -> np.ndarray:
    """Bryant XYZ angles (roll, pitch, yaw) of ``R = Rx Ry Rz``, eq. (3.5) with atan2.

    ``pitch = asin(a13)`` (in [-90, 90] deg, as Bryant pitch is by definition),
    ``roll = atan2(-a23, a33)``, ``yaw = atan2(-a12, a11)``; the printed
    ``asin(-a23 / cos(pitch))`` and ``asin(-a12 / cos(pitch))`` are the same
    sines but lose the quadrant of angles beyond +-90 deg. Shape (..., 3).
    """
    R = np.asarray(R, dtype=float)
    pitch = np.arcsin(np.clip(R[..., 0, 2], -1.0, 1.0))
    roll = np.arctan2(-R[..., 1, 2], R[..., 2, 2])
    yaw = np.arctan2(-R[..., 0, 1], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def mean_heading(heading: np.ndarray) -> float:
    """Circular mean of headings, rad, in (-pi, pi]."""
    heading = np.asarray(heading, dtype=float)
    return float(np.arctan2(np.mean(np.sin(heading)), np.mean(np.cos(heading))))


def zyx_euler_to_bryant(
    euler_zyx: np.ndarray,
    *,
    heading_reference: float | str = 0.0,
    unwrap: bool = True,
) -> np.ndarray:
    """AHRS ZYX Euler angles (A in N) to model Bryant XYZ angles (S in 0), eqs. (3.4)-(3.5).

    ``R_0S = T^AHRS R_NA T^AHRS`` (eq. 3.4) with
    ``R_NA = Rz(psi - psi_0) Ry(theta) Rx(phi)``: the inertial frame 0 is
    (X horizontal at heading ``psi_0`` = ``heading_reference``, Y 90 deg to
    its left, Z up); with ``psi_0 = 0``, (north, west, up). For small roll
    and pitch, Bryant (roll, pitch, yaw) is about (phi, -theta, -(psi - psi_0)):
    positive pitch lowers the bow in the model and raises it in the AHRS, and
    yaw is measured anticlockwise seen from above while a heading is clockwise.

    Why a heading reference: in Bryant XYZ angles yaw is the *last* rotation,
    so roll and pitch are tilts about the inertial X and Y axes. With X north
    and the ship heading 218 deg they would mix the ship's roll and pitch (a
    heel of 2 deg would read mostly as "pitch"). Referring yaw to the mean
    heading, as the model's seakeeping frame does (X along the mean heading),
    keeps Bryant roll and pitch close to the ship's own.

    Args:
        euler_zyx: (N, 3) rad, (phi, theta, psi).
        heading_reference: rad clockwise from north, the inertial X axis; or
            ``"mean"`` for the circular mean of psi.
        unwrap: Unwrap yaw along the samples (``np.unwrap``) so that it is
            continuous; its first value is in (-pi, pi].

    Returns:
        (N, 3) rad, (roll, pitch, yaw).
    """
    euler = np.array(euler_zyx, dtype=float)
    if isinstance(heading_reference, str):
        if heading_reference != "mean":
            raise ParameterError(f"heading_reference must be a number or 'mean', got {heading_reference!r}",
                                 name="heading_reference")
        heading_reference = mean_heading(euler[..., 2])
    euler[..., 2] = euler[..., 2] - heading_reference
    R_NA = np.swapaxes(ahrs_rotation_matrix(euler), -1, -2)
    R_0S = T_AHRS @ R_NA @ T_AHRS  # eq. (3.4)
    angles = bryant_from_rotation(R_0S)
    if unwrap and angles.ndim == 2 and angles.shape[0] > 1:
        angles[:, 2] = np.unwrap(angles[:, 2])
    return angles


# ---------------------------------------------------------------------------
# AHRS recordings
# ---------------------------------------------------------------------------


def _checked_array(value, shape_tail, name, source):
    try:
        array = np.array(value, dtype=float, copy=True)
    except (TypeError, ValueError):
        raise DataFormatError(
            f"{name} is not numeric", file=source, field=name, expected="an array of numbers"
        ) from None
    if array.ndim != 1 + len(shape_tail) or array.shape[1:] != shape_tail:
        raise DataFormatError(
            f"{name} has shape {array.shape}",
            file=source,
            field=name,
            expected="shape (N,)" if not shape_tail else "shape (N, 3)",
        )
    bad = np.flatnonzero(~np.isfinite(array.reshape(array.shape[0], -1)).all(axis=1))
    if bad.size:
        raise DataFormatError(
            f"{name} holds NaN or infinity",
            file=source,
            frame=int(bad[0]),
            field=name,
            expected="finite values",
        )
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class AhrsRecording:
    """One AHRS recording in the sensor's axes (module docstring), SI units.

    Build from the sensor's units with :meth:`from_sensor_units` (degrees,
    deg/s, G). Construction copies and checks every array: shapes, finite
    values, strictly increasing uniform time (relative tolerance
    :data:`data_io.filtering.UNIFORM_TIME_RTOL`); bad input raises
    :class:`DataFormatError` naming ``source``, the frame and the field.

    Attributes:
        time: (N,) s.
        euler_zyx: (N, 3) rad, (roll phi, pitch theta, yaw psi), ZYX sequence, A in N.
        angular_velocity: (N, 3) rad/s, ``w_NA_A``.
        specific_force: (N, 3) m/s^2, accelerometer reading ``f_A`` (gravity included).
        source: Where the data came from (file name), for messages.
    """

    time: np.ndarray
    euler_zyx: np.ndarray
    angular_velocity: np.ndarray
    specific_force: np.ndarray
    source: str | None = None

    def __post_init__(self) -> None:
        time = _checked_array(self.time, (), "time", self.source)
        object.__setattr__(self, "time", time)
        n = time.shape[0]
        for name in ("euler_zyx", "angular_velocity", "specific_force"):
            array = _checked_array(getattr(self, name), (3,), name, self.source)
            if array.shape[0] != n:
                raise DataFormatError(
                    f"{name} has {array.shape[0]} samples, time has {n}",
                    file=self.source,
                    field=name,
                    expected=f"{n} samples",
                )
            object.__setattr__(self, name, array)
        try:
            sample_interval(time)
        except DataFormatError as error:
            raise DataFormatError(
                error.message,
                file=self.source,
                frame=error.frame,
                field=error.field,
                expected=error.expected,
            ) from None
        where = {"file": self.source}
        check_finite_in_range(time, "time", -TIME_LIMIT, TIME_LIMIT, "s", where=where)
        for axis, name, limit in ((0, "roll", ROLL_LIMIT), (1, "pitch", PITCH_LIMIT), (2, "yaw", HEADING_LIMIT)):
            check_finite_in_range(self.euler_zyx[:, axis], name, -limit, limit, "rad", where=where)
        check_finite_in_range(self.angular_velocity, "angular_velocity", -ANGULAR_VELOCITY_LIMIT,
                              ANGULAR_VELOCITY_LIMIT, "rad/s", where=where)
        check_finite_in_range(self.specific_force, "specific_force", -SPECIFIC_FORCE_LIMIT,
                              SPECIFIC_FORCE_LIMIT, "m/s^2", where=where)
        magnitude = float(np.mean(np.linalg.norm(self.specific_force, axis=1)))
        if abs(magnitude - 1.0) <= UNIT_CHECK_RTOL:
            raise DataFormatError(
                f"the mean specific force is {magnitude:.4g} m/s^2, about 1: the accelerations are in G; "
                "build the recording with AhrsRecording.from_sensor_units, which converts G to m/s^2",
                file=self.source, field="specific_force",
                expected=f"m/s^2: a mean magnitude near g = {STANDARD_GRAVITY} m/s^2 for a sensor on a ship",
            )  # fmt: skip

    @classmethod
    def from_sensor_units(
        cls,
        time: np.ndarray,
        euler_zyx_degrees: np.ndarray,
        angular_velocity_degrees_per_second: np.ndarray,
        acceleration_g: np.ndarray,
        *,
        source: str | None = None,
    ) -> "AhrsRecording":
        """From the AHRS400's units: degrees, deg/s, and G (:data:`G_TO_METRES_PER_SECOND_SQUARED`).

        Raises:
            DataFormatError: the accelerations' mean magnitude is about 9.8 (m/s^2 given
                where G is expected, :data:`UNIT_CHECK_RTOL`), or any check of the constructor.
        """
        acceleration = np.asarray(acceleration_g, dtype=float)
        if acceleration.ndim == 2 and acceleration.shape[1] == 3 and acceleration.size:
            with np.errstate(invalid="ignore", over="ignore"):
                magnitude = float(np.mean(np.linalg.norm(acceleration, axis=1)))
            if abs(magnitude / STANDARD_GRAVITY - 1.0) <= UNIT_CHECK_RTOL:
                raise DataFormatError(
                    f"the accelerations' mean magnitude is {magnitude:.4g}, about g in m/s^2: they are in "
                    "m/s^2, not G; divide them by G_TO_METRES_PER_SECOND_SQUARED, or build the "
                    "recording with AhrsRecording(...), which takes m/s^2",
                    file=source, field="acceleration_g",
                    expected="G: a mean magnitude near 1 for a sensor on a ship",
                )  # fmt: skip
        return cls(
            time,
            np.asarray(euler_zyx_degrees, dtype=float) * DEGREES,
            np.asarray(angular_velocity_degrees_per_second, dtype=float) * DEGREES,
            np.asarray(acceleration_g, dtype=float) * G_TO_METRES_PER_SECOND_SQUARED,
            source=source,
        )

    @property
    def sample_rate(self) -> float:
        """Hz."""
        return 1.0 / sample_interval(self.time)


def process_ahrs(
    recording: AhrsRecording,
    *,
    cutoffs: ShipImuCutoffs = SHIP_IMU_CUTOFFS,
    gravity: float = GRAVITY,
    gravity_mode: str = "subtract",
    heading_reference: float | str = "mean",
) -> ShipMotion:
    """AHRS recording to :class:`ShipMotion` in model axes (thesis section 3.2.1).

    Steps (module docstring): gravity, filtering, angular acceleration by
    O(h^4) differences of the filtered angular velocity (eq. 3.2, corrected)
    filtered again, axes by eq. (3.3), angles by eqs. (3.4)-(3.5) (atan2).
    Every filter is :func:`data_io.filtering.lowpass` with the ``cutoffs``
    (Table 3.1 by default; the angle cutoffs apply to the sensor's roll, pitch
    and yaw, the vector cutoffs to the sensor's axes).

    Args:
        recording: The AHRS data (SI units, sensor axes).
        cutoffs: Low-pass cutoffs, Hz; ``dataclasses.replace(SHIP_IMU_CUTOFFS, ...)``
            to change some.
        gravity: m/s^2, the gravity removed (thesis: 9.807). A still, level
            sensor reading exactly 1 G leaves 9.807 - 9.80665 = 3.5e-4 m/s^2:
            the model adds back the same 9.807, so the specific force it sees
            is the one measured.
        gravity_mode: ``"subtract"``: eq. (3.1) in the sensor axes with the
            unfiltered Euler angles, before filtering, as the thesis does.
            ``"keep"``: filter the reading with gravity included, change axes,
            and remove gravity with the filtered model-axes angles
            (:meth:`ShipMotion.from_specific_force`). The two differ by the
            filtering of the gravity projection only.
        heading_reference: The inertial X axis, rad clockwise from north
            (magnetic for the AHRS400), or ``"mean"`` (default): the
            recording's mean heading, the model's seakeeping frame
            (:func:`zyx_euler_to_bryant` says why). The ShipMotion does not
            keep it: recordings to be joined (:func:`concatenate_motions`)
            need one numeric value.

    Returns:
        ShipMotion with ``deck_point`` (0, 0, 0): the AHRS location is the
        origin of the ship frame; move it with :meth:`ShipMotion.at_point`.

    Raises:
        DataFormatError: the processed data fail a check of
            :class:`ShipMotion` (or a filter's), with ``file`` =
            ``recording.source``.
    """
    if gravity_mode not in ("subtract", "keep"):
        raise ParameterError(f"gravity_mode must be 'subtract' or 'keep', got {gravity_mode!r}", name="gravity_mode")
    check_parameter(gravity, "gravity", 0.0, GRAVITY_LIMIT, "m/s^2", low_open=True)
    if not isinstance(heading_reference, str):
        check_parameter(heading_reference, "heading_reference", -HEADING_LIMIT, HEADING_LIMIT, "rad")
    try:
        return _process_ahrs(recording, cutoffs, gravity, gravity_mode, heading_reference)
    except DataFormatError as error:
        if error.file is not None:
            raise
        raise DataFormatError(
            error.message, file=recording.source, line=error.line, frame=error.frame,
            field=error.field, expected=error.expected,
        ) from None  # fmt: skip


def _process_ahrs(recording, cutoffs, gravity, gravity_mode, heading_reference) -> ShipMotion:
    """:func:`process_ahrs` after the argument checks; errors do not name the file yet."""
    h = sample_interval(recording.time)
    rate = 1.0 / h

    # 1. gravity, eq. (3.1), sensor axes
    if gravity_mode == "subtract":
        translational = subtract_gravity(
            recording.specific_force, recording.euler_zyx, gravity=gravity
        )
    else:
        translational = recording.specific_force
    # 2. filter (the G -> m/s^2 factor was applied at the boundary; filtering is linear)
    translational = lowpass(translational, rate, cutoffs.acceleration)

    # 3. angles (yaw unwrapped first, so a heading through north filters smoothly),
    #    angular velocity, and its O(h^4) derivative, filtered after differentiation
    euler = np.array(recording.euler_zyx)
    euler[:, 2] = np.unwrap(euler[:, 2])
    euler = lowpass(euler, rate, cutoffs.angles)
    angular_velocity_A = lowpass(recording.angular_velocity, rate, cutoffs.angular_velocity)
    angular_acceleration_A = lowpass(
        central_difference(angular_velocity_A, h), rate, cutoffs.angular_acceleration
    )

    # 4. model axes, eqs. (3.3)-(3.5)
    angles = zyx_euler_to_bryant(euler, heading_reference=heading_reference)
    angular_velocity = angular_velocity_A @ T_AHRS.T
    angular_acceleration = angular_acceleration_A @ T_AHRS.T
    translational = translational @ T_AHRS.T
    if gravity_mode == "subtract":
        return ShipMotion(
            recording.time, angles, angular_velocity, angular_acceleration, translational
        )
    return ShipMotion.from_specific_force(
        recording.time,
        angles,
        angular_velocity,
        angular_acceleration,
        translational,
        gravity=gravity,
    )


# ---------------------------------------------------------------------------
# NAV substitution (section 3.2.2)
# ---------------------------------------------------------------------------


def slice_motion(motion: ShipMotion, start: float, stop: float) -> ShipMotion:
    """The samples of ``motion`` with ``start <= time <= stop`` (s), as a new ShipMotion."""
    keep = (motion.time >= start) & (motion.time <= stop)
    if np.count_nonzero(keep) < 2:
        raise ParameterError(
            f"window [{start}, {stop}] s holds fewer than 2 samples of a motion spanning "
            f"[{motion.time[0]}, {motion.time[-1]}] s",
            name="start, stop", expected="a window holding at least 2 of the motion's samples",
        )  # fmt: skip
    return ShipMotion(
        motion.time[keep],
        motion.angles[keep],
        motion.angular_velocity[keep],
        motion.angular_acceleration[keep],
        motion.acceleration[keep],
        deck_point=motion.deck_point,
    )


def concatenate_motions(
    motions: Sequence[ShipMotion], *, gap_tolerance: float = UNIFORM_TIME_RTOL
) -> ShipMotion:
    """Join consecutive recordings into one continuous series (section 3.2.2).

    The NAV sensor wrote continuous 20-minute files; an AHRS recording may
    straddle two of them, so all of a participant's files are joined first.
    Each recording must start one sample interval after the previous one
    ends, within ``gap_tolerance`` sample intervals, with the same sample
    interval (relative tolerance :data:`data_io.filtering.UNIFORM_TIME_RTOL`)
    and deck point. Yaw is re-unwrapped across the joins.

    Time. Nothing is resampled: the joined time must be uniform to the
    tolerance every later step checks (:func:`data_io.filtering.sample_interval`
    with :data:`~data_io.filtering.UNIFORM_TIME_RTOL`, used by the filters,
    the differences and :func:`~data_io.ship_motion.fill_derivatives`), so
    ``gap_tolerance`` is at most :data:`~data_io.filtering.UNIFORM_TIME_RTOL`
    and the joined time is checked as a whole. Whatever this accepts, the rest
    of the pipeline accepts; a file that starts a fraction of a sample late
    (0.04 s at 10 Hz) is refused, not joined.

    Heading reference. A :class:`ShipMotion` does not record the heading its
    yaw is measured from (the inertial X axis, ``heading_reference`` of
    :func:`process_ahrs` and :func:`data_io.instruments.seapath.seapath_motion`).
    Recordings processed with ``heading_reference="mean"`` each refer yaw to
    their own mean heading, and joined they would show a yaw step of the
    difference. Process every recording to be joined with one *numeric*
    ``heading_reference``. As a check, the yaw across each join must continue
    what the yaw rates at its two sides predict (trapezoidal rule), modulo
    2 pi, to within :data:`JOIN_YAW_STEP_TOLERANCE`; a smaller difference of
    heading references passes unnoticed.

    Args:
        motions: The recordings, in time order.
        gap_tolerance: Largest ``|start - previous end - h|`` in sample
            intervals ``h``, ``0 <= gap_tolerance <= UNIFORM_TIME_RTOL``.

    Raises:
        DataFormatError: naming the recording (``frame`` = its index in
            ``motions``) that overlaps, leaves a gap, has another rate or deck
            point, or steps in yaw at its start.
        ParameterError: no recordings, or ``gap_tolerance`` out of range.
    """
    if len(motions) == 0:
        raise ParameterError("no recordings to concatenate", name="motions", expected="one or more recordings")
    if not 0.0 <= gap_tolerance <= UNIFORM_TIME_RTOL:
        raise ParameterError(
            f"gap_tolerance must be in [0, UNIFORM_TIME_RTOL = {UNIFORM_TIME_RTOL:g}] sample "
            f"intervals, got {gap_tolerance!r}: a wider join makes a series that "
            "data_io.filtering.sample_interval rejects as not uniform",
            name="gap_tolerance", expected=f"a number of sample intervals in [0, {UNIFORM_TIME_RTOL:g}]",
        )  # fmt: skip
    h = sample_interval(motions[0].time)
    for index in range(1, len(motions)):
        previous, current = motions[index - 1], motions[index]
        h_current = sample_interval(current.time)
        if abs(h_current - h) > UNIFORM_TIME_RTOL * h:
            raise DataFormatError(
                f"sample interval {h_current:.6g} s differs from {h:.6g} s",
                frame=index,
                field="time",
                expected="recordings at one sample rate",
            )
        step = float(current.time[0] - previous.time[-1])
        if abs(step - h) > gap_tolerance * h:
            kind = "overlaps the previous one" if step < h else "leaves a gap after the previous one"
            raise DataFormatError(
                f"recording {index} {kind}: it starts {step:.6g} s after recording "
                f"{index - 1} ends",
                frame=index,
                field="time",
                expected=(
                    f"a start one sample interval ({h:.6g} s) after the previous end, "
                    f"within {gap_tolerance:g} of it"
                ),
            )
        if not np.array_equal(current.deck_point, motions[0].deck_point):
            raise DataFormatError(
                "deck point differs from the first recording's",
                frame=index,
                field="deck_point",
                expected=f"{motions[0].deck_point}",
            )
        yaw_step = _join_yaw_step(previous, current, step)
        if abs(yaw_step) > JOIN_YAW_STEP_TOLERANCE:
            raise DataFormatError(
                f"yaw steps by {np.degrees(yaw_step):.3g} deg between recording {index - 1}'s "
                f"end and recording {index}'s start, beyond what the yaw rates explain: "
                "were they processed with different heading references (heading_reference="
                "'mean' refers each to its own mean heading)? Process them with one fixed, "
                "numeric heading_reference",
                frame=index,
                field="yaw",
                expected=(
                    f"a yaw step within {np.degrees(JOIN_YAW_STEP_TOLERANCE):g} deg of the "
                    "rates' prediction"
                ),
            )
    time = np.concatenate([m.time for m in motions])
    try:
        sample_interval(time)
    except DataFormatError as error:
        # each recording and each join is within tolerance, but their mixture is not
        ends = np.cumsum([len(m) for m in motions])
        index = int(np.searchsorted(ends, error.frame, side="right"))
        raise DataFormatError(
            f"the joined time is not uniform at its sample {error.frame} ({error.message})",
            frame=index,
            field="time",
            expected=error.expected,
        ) from None
    angles = np.concatenate([m.angles for m in motions])
    angles[:, 2] = np.unwrap(angles[:, 2])
    return ShipMotion(
        time,
        angles,
        np.concatenate([m.angular_velocity for m in motions]),
        np.concatenate([m.angular_acceleration for m in motions]),
        np.concatenate([m.acceleration for m in motions]),
        deck_point=motions[0].deck_point,
    )


def _yaw_rate(motion: ShipMotion, sample: int) -> float:
    """d(yaw)/dt at one sample from ``theta_dot = E(theta)^-1 w``, rad/s."""
    E = bryant_rate_matrix(motion.angles[sample])
    return float(np.linalg.solve(E, motion.angular_velocity[sample])[2])


def _join_yaw_step(previous: ShipMotion, current: ShipMotion, step: float) -> float:
    """Yaw at ``current``'s start minus its prediction from ``previous``, wrapped to (-pi, pi]."""
    predicted = previous.angles[-1, 2] + 0.5 * step * (
        _yaw_rate(previous, -1) + _yaw_rate(current, 0)
    )
    difference = float(current.angles[0, 2] - predicted)
    return float(np.angle(np.exp(1j * difference)))


ALIGNMENT_CHANNELS = ("roll", "pitch", "roll_rate", "pitch_rate", "yaw_rate")
"""What :func:`align_to_reference` correlates, jointly: the Bryant roll and pitch angles and the three
components of the angular velocity in ship axes (the AHRS's gyros; the NAV's from its differentiated
angles). Heave and accelerations are left out: the NAV log may have no heave, and measures no surge or
sway."""

_CHANNEL_COLUMNS = {"roll": ("angles", 0), "pitch": ("angles", 1), "yaw": ("angles", 2),
                    "roll_rate": ("angular_velocity", 0), "pitch_rate": ("angular_velocity", 1),
                    "yaw_rate": ("angular_velocity", 2)}


def _channels(motion: ShipMotion, channels: Sequence[str]) -> np.ndarray:
    """(N, C) the named channels of ``motion`` (keys of ``_CHANNEL_COLUMNS``)."""
    return np.column_stack([getattr(motion, _CHANNEL_COLUMNS[name][0])[:, _CHANNEL_COLUMNS[name][1]]
                            for name in channels])


@dataclass(frozen=True)
class NavAlignment:
    """Where an AHRS recording lies in the NAV series (:func:`align_to_reference`).

    Attributes:
        offset: s; a sample at AHRS time t is at NAV time ``t + offset``.
        channels: The quantities correlated jointly (:data:`ALIGNMENT_CHANNELS`).
        joint: Their joint cross-correlation (:func:`data_io.sync.estimate_time_offset`;
            ``joint.channel_correlation`` holds each one's r at the offset).
    """

    offset: float
    channels: tuple[str, ...]
    joint: TimeOffset

    @property
    def channel(self) -> str:
        """The channels correlated, for messages (``"roll+pitch+..."``)."""
        return "+".join(self.channels)

    @property
    def correlation(self) -> float:
        """Peak correlation coefficient: the mean of the channels' r."""
        return self.joint.correlation


def align_to_reference(
    recording: ShipMotion,
    reference: ShipMotion,
    *,
    ambiguity_ratio: float = AMBIGUITY_RATIO,
    max_lag: float | None = None,
    channels: Sequence[str] = ALIGNMENT_CHANNELS,
) -> NavAlignment:
    """Offset of ``recording`` (AHRS) in ``reference`` (NAV) by cross-correlation (section 3.2.2).

    The thesis cross-correlated pitch, and roll where pitch gave "several correlations of equally large
    magnitude": the ship's narrow-band motion correlates nearly as well one wave period off. Here
    ``channels`` (roll, pitch and the three angular rates by default) are correlated jointly, one r per
    candidate offset, the mean of the channels' Pearson r (:func:`data_io.sync.estimate_time_offset`), with
    the recording wholly inside the reference: roll and pitch move at different periods, and the rates
    weigh their higher frequencies, so a wrong offset that suits one channel is outvoted by the others. A
    gap in the recording (a faulty stretch cut out) takes no part. The search covers every offset that
    puts the recording inside the reference unless ``max_lag`` narrows it: the thesis searched the whole
    NAV recording, the computers' clocks being set by hand (section 2.13.1), and a window that misses the
    true offset leaves only wrong peaks, one wave period apart, to choose from.

    Args:
        recording: The recording to place (its own clock).
        reference: The continuous series (:func:`concatenate_motions`).
        ambiguity_ratio: Second-to-highest peak ratio counted as ambiguous
            (:data:`data_io.sync.AMBIGUITY_RATIO`).
        max_lag: s, search only offsets within +-max_lag of 0 (None: all).
        channels: Names from :data:`ALIGNMENT_CHANNELS` (and ``"yaw"``).

    Raises:
        DataFormatError: the joint correlation is ambiguous (its message gives both offsets and their r), or
            the recording does not fit inside the reference (within ``max_lag``). Both are ValueErrors.
    """
    channels = tuple(channels)
    unknown = [name for name in channels if name not in _CHANNEL_COLUMNS]
    if unknown or not channels:
        raise ParameterError(f"{unknown or channels!r}", name="channels",
                             expected=f"one or more of {tuple(_CHANNEL_COLUMNS)}")
    joint = estimate_time_offset(reference.time, _channels(reference, channels), recording.time,
                                 _channels(recording, channels), min_overlap=1.0, ambiguity_ratio=ambiguity_ratio,
                                 max_lag=max_lag)
    if joint.ambiguous:
        second = joint.r[np.argmin(np.abs(joint.lags - joint.second_peak_offset))]
        raise DataFormatError(
            f"the joint cross-correlation of {', '.join(channels)} is ambiguous: offsets {joint.offset:.2f} s "
            f"(r = {joint.correlation:.3f}) and {joint.second_peak_offset:.2f} s (r = {second:.3f}) match "
            f"about as well, the second at {joint.second_peak_ratio:.3f} of the first (threshold "
            f"{ambiguity_ratio}); a longer recording or other channels may tell them apart",
            field="time", expected="one correlation peak clearly above the others",
        )  # fmt: skip
    return NavAlignment(offset=joint.offset, channels=channels, joint=joint)


def align_recordings(
    recordings: Sequence[ShipMotion],
    reference: ShipMotion,
    *,
    ambiguity_ratio: float = AMBIGUITY_RATIO,
) -> list[NavAlignment]:
    """Align each AHRS recording of a session in the NAV series (section 3.2.2, Figure 3.10).

    :func:`align_to_reference` for every recording, then the thesis' check
    that the algorithm worked: recordings given in the order they were made
    must land in the NAV series in that order, without overlapping
    ("all of the recordings align chronologically").

    Raises:
        DataFormatError: a recording lands before the end of the previous one
            (``frame`` = its index), or a correlation is ambiguous.
    """
    alignments = [
        align_to_reference(recording, reference, ambiguity_ratio=ambiguity_ratio)
        for recording in recordings
    ]
    for index in range(1, len(recordings)):
        previous_end = recordings[index - 1].time[-1] + alignments[index - 1].offset
        start = recordings[index].time[0] + alignments[index].offset
        if start <= previous_end:
            raise DataFormatError(
                f"recording {index} aligns at NAV time {start:.2f} s, before recording "
                f"{index - 1} ends ({previous_end:.2f} s): not chronological, check its "
                f"correlation (channels {alignments[index].channel}, r = "
                f"{alignments[index].correlation:.3f})",
                frame=index, field="time", expected="recordings landing in the NAV series in the order they were made",
            )  # fmt: skip
    return alignments


def nav_substitute(
    recording_time: np.ndarray, reference: ShipMotion, offset: float
) -> ShipMotion:
    """The NAV window matching an AHRS recording, on the AHRS clock (section 3.2.2).

    Cuts ``reference`` to the recording's span ``[t0 + offset, t1 + offset]``
    and shifts its time by ``-offset``, so it stands in for the faulty AHRS
    data with the AHRS recording's time stamps' clock (the NAV samples are
    kept, not resampled).

    Args:
        recording_time: (N,) s, the AHRS recording's time stamps.
        reference: NAV series.
        offset: s, from :func:`align_to_reference`.
    """
    recording_time = np.asarray(recording_time, dtype=float)
    if recording_time.ndim != 1 or recording_time.size < 2:
        raise DataFormatError(f"recording_time has shape {recording_time.shape}", field="recording_time",
                              expected="(N,) time stamps, N >= 2")
    check_finite_in_range(recording_time, "recording_time", -TIME_LIMIT, TIME_LIMIT, "s")
    if not np.all(np.diff(recording_time) > 0):
        k = int(np.flatnonzero(np.diff(recording_time) <= 0)[0]) + 1
        raise DataFormatError("recording_time does not increase", frame=k, field="recording_time",
                              expected="strictly increasing time stamps")
    offset = check_parameter(offset, "offset", -TIME_LIMIT, TIME_LIMIT, "s")
    window = slice_motion(reference, recording_time[0] + offset, recording_time[-1] + offset)
    return ShipMotion(
        window.time - offset,
        window.angles,
        window.angular_velocity,
        window.angular_acceleration,
        window.acceleration,
        deck_point=window.deck_point,
    )
