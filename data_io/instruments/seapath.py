"""Kongsberg Seapath attitude logs (NMEA ``$PSXN,23``) as ship motion.

Stands in for the thesis' NAV data (section 3.2.2): the public recordings of
the research icebreaker Nathaniel B. Palmer (cruise NBP1406, bundled in
``data_io/data/recordings/nbp1406``) hold two independent Seapath units, logged on one computer, a
two-sensor time-synchronisation case (:func:`seapath_time_offset`).

File format (one record a line)::

    2014-08-01T00:00:00.522000Z $PSXN,23,0.35,-1.74,218.26,0.58*13

a logger UTC time stamp (ISO 8601) and an NMEA-0183 sentence, ``*`` and two
hex digits of checksum (XOR of the characters between ``$`` and ``*``). Every
line's checksum is verified. ``$PSXN,23,roll,pitch,heading,heave``: roll in
degrees, positive port side up; pitch in degrees, positive bow up; heading in
degrees true (clockwise from north); heave in metres, positive down (the
sensor's NED convention); heave may be empty. Other sentences are checked and
skipped.

Conversions at this boundary (named constants): degrees to radians
(:data:`DEGREES`); time stamps to seconds since ``epoch``.

Conventions of the result (:class:`~data_io.ship_motion.ShipMotion`): the
Seapath's roll, pitch and heading are taken as ZYX Euler angles of the
vessel's (forward, starboard, down) axes in north-east-down, like the AHRS's
(section 3.2.1), and converted with the same eqs. (3.4)-(3.5)
(:func:`data_io.instruments.ship_imu.zyx_euler_to_bryant`): model axes X forward, Y port,
Z up; inertial frame 0 with X horizontal along a reference heading psi_0
(default the log's circular mean heading, the model's seakeeping frame; 0 for
true north), Y to its left, Z up. So Bryant roll is about Seapath roll (both
lift the port side), Bryant pitch about minus Seapath pitch (the model's
positive pitch about +Y lowers the bow), and Bryant yaw about minus
(heading - psi_0), anticlockwise seen from above (with psi_0 = 0 a heading of
218 deg gives yaw 142 deg = -218 deg), computed with atan2 and unwrapped.
Referring yaw to the mean heading matters: Bryant roll and pitch are tilts
about the inertial X and Y axes, so with X north and the ship heading
218 deg they would mix the ship's roll and pitch.

What is not measured: the ``$PSXN,23`` sentence holds attitude and heave only.
Angular velocity and acceleration are derived from the low-passed angles by
O(h^4) differences through the Bryant-rate relation
(:func:`data_io.ship_motion.fill_derivatives`); the vertical acceleration of
the measurement point from the heave by two O(h^4) differentiations, each
followed by the low-pass; surge and sway accelerations are not measured and
are set to zero (at 1 Hz, wave-induced horizontal accelerations are missing
from the result). Without heave the vertical acceleration is zero too
(:attr:`SeapathLog.has_heave`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np

from data_io._files import atomic_write, read_file_bytes
from data_io.checks import HEAVE_LIMIT, PITCH_LIMIT, ROLL_LIMIT, parse_decimal
from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import central_difference, lowpass
from data_io.instruments.ship_imu import DEGREES, zyx_euler_to_bryant
from data_io.ship_motion import ShipMotion, fill_derivatives, rotation_ship_to_inertial
from data_io.sync import TimeOffset, estimate_time_offset

__all__ = [
    "DEGREES",
    "JITTER_TOLERANCE",
    "SEAPATH_CUTOFFS",
    "SeapathCutoffs",
    "SeapathLog",
    "nmea_checksum",
    "read_seapath",
    "seapath_motion",
    "seapath_time_offset",
    "write_seapath_log",
]

JITTER_TOLERANCE = 0.1
"""Largest deviation of a logger time stamp from the straight line fitted to
all of them, as a fraction of the sample interval; a step outside 0.5 to 1.5
intervals (a missing or duplicated record) is refused before that."""


@dataclass(frozen=True)
class SeapathCutoffs:
    """Low-pass cutoffs for 1 Hz Seapath attitude, Hz.

    Table 3.1's AHRS cutoffs (0.4-0.7 Hz) are at or above this logger's
    Nyquist frequency (0.5 Hz), so these were chosen by Winter's residual
    analysis (:func:`data_io.filtering.residual_analysis`, default grid) on
    the NBP1406 s330 log (``notebooks/imu_processing.ipynb``), rounded down
    to 0.01 Hz as the thesis advises (section 3.2.1).
    """

    roll: float = 0.13  # Hz, residual analysis of NBP1406 s330 roll (0.134)
    pitch: float = 0.19  # Hz, residual analysis of NBP1406 s330 pitch (0.193)
    yaw: float = 0.19  # Hz, residual analysis of NBP1406 s330 heading (0.191)
    angular_velocity: float = 0.19  # Hz, as pitch (the derivative of the angles)
    heave: float = 0.19  # Hz, residual analysis of NBP1406 s330 heave (0.193)

    @property
    def angles(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) cutoffs, Hz."""
        return (self.roll, self.pitch, self.yaw)


SEAPATH_CUTOFFS = SeapathCutoffs()


def nmea_checksum(body: str) -> int:
    """XOR of the characters of an NMEA sentence between ``$`` and ``*``."""
    value = 0
    for character in body:
        value ^= ord(character)
    return value


@dataclass(frozen=True)
class SeapathLog:
    """The ``$PSXN,23`` records of one log file, in the sensor's conventions, SI units.

    Attributes:
        path: The file.
        epoch: UTC instant that time 0 refers to.
        timestamp: (N,) s since ``epoch``, the logger's time stamps as written.
        time: (N,) s since ``epoch``, uniform: the least-squares line through
            ``timestamp`` against record number (the logger's jitter removed;
            its slope is the sensor's output interval on the logger's clock).
        roll: (N,) rad, positive port side up.
        pitch: (N,) rad, positive bow up.
        heading: (N,) rad true, clockwise from north, unwrapped.
        heave: (N,) m, positive down, or None when the log has none.
        line: (N,) 1-based line number of each record, for messages.
    """

    path: Path
    epoch: datetime
    timestamp: np.ndarray
    time: np.ndarray
    roll: np.ndarray
    pitch: np.ndarray
    heading: np.ndarray
    heave: np.ndarray | None
    line: np.ndarray

    @property
    def has_heave(self) -> bool:
        """Whether the records carry heave."""
        return self.heave is not None

    @property
    def sample_interval(self) -> float:
        """s."""
        return float(self.time[1] - self.time[0])

    @property
    def euler_zyx(self) -> np.ndarray:
        """(N, 3) rad, (roll, pitch, heading) as ZYX Euler angles in north-east-down."""
        return np.column_stack([self.roll, self.pitch, self.heading])


_PSXN23_FIELDS = ("roll", "pitch", "heading", "heave")
# physical range of each field in the file's units (data_io.checks): degrees, degrees true, m
_PSXN23_RANGES = {"roll": (-np.degrees(ROLL_LIMIT), np.degrees(ROLL_LIMIT), "deg"),
                  "pitch": (-np.degrees(PITCH_LIMIT), np.degrees(PITCH_LIMIT), "deg"),
                  "heading": (0.0, 360.0, "deg true"), "heave": (-HEAVE_LIMIT, HEAVE_LIMIT, "m")}


def _parse_time(text: str, path: Path, line: int) -> datetime:
    try:
        stamp = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        stamp = None
    if stamp is None or stamp.tzinfo is None:
        raise DataFormatError(
            f"could not parse time stamp {text!r}",
            file=path,
            line=line,
            field="timestamp",
            expected="an ISO 8601 UTC time such as 2014-08-01T00:00:00.522000Z",
        )
    return stamp.astimezone(timezone.utc)


def _split_sentence(sentence: str, path: Path, line: int) -> list[str]:
    if not sentence.startswith("$") or "*" not in sentence:
        raise DataFormatError(
            f"not an NMEA sentence: {sentence[:40]!r}",
            file=path,
            line=line,
            field="sentence",
            expected="$<fields>*<two hex digits>",
        )
    body, _, checksum = sentence[1:].rpartition("*")
    checksum = checksum.strip()
    try:
        stated = int(checksum, 16) if len(checksum) == 2 else None
    except ValueError:
        stated = None
    if stated is None:
        raise DataFormatError(
            f"checksum {checksum!r} is not two hex digits (truncated line?)",
            file=path,
            line=line,
            field="checksum",
            expected="two hex digits after '*'",
        )
    computed = nmea_checksum(body)
    if computed != stated:
        raise DataFormatError(
            f"checksum mismatch: sentence says {stated:02X}, contents give {computed:02X}",
            file=path,
            line=line,
            field="checksum",
            expected=f"{computed:02X}",
        )
    return body.split(",")


def _uniform_time(timestamp: np.ndarray, lines: np.ndarray, path: Path) -> np.ndarray:
    steps = np.diff(timestamp)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise DataFormatError(
            f"time stamp does not increase ({steps[k - 1]:.6g} s after the previous record)",
            file=path,
            line=int(lines[k]),
            field="timestamp",
            expected="strictly increasing time stamps",
        )
    median = float(np.median(steps))
    bad = np.flatnonzero((steps < 0.5 * median) | (steps > 1.5 * median))
    if bad.size:
        k = int(bad[0]) + 1
        raise DataFormatError(
            f"irregular time stamps: {steps[k - 1]:.6g} s after the previous record, "
            f"median interval {median:.6g} s (a missing or extra record?)",
            file=path,
            line=int(lines[k]),
            field="timestamp",
            expected="one record per sample interval",
        )
    index = np.arange(timestamp.size)
    slope, intercept = np.polyfit(index, timestamp, 1)
    fitted = intercept + slope * index
    residual = np.abs(timestamp - fitted)
    worst = int(np.argmax(residual))
    if residual[worst] > JITTER_TOLERANCE * slope:
        raise DataFormatError(
            f"irregular time stamps: {residual[worst]:.6g} s off the uniform fit "
            f"(interval {slope:.6g} s)",
            file=path,
            line=int(lines[worst]),
            field="timestamp",
            expected=f"jitter below {JITTER_TOLERANCE:g} of the interval",
        )
    return fitted


def read_seapath(path: str | os.PathLike, *, epoch: datetime | None = None) -> SeapathLog:
    """Read the ``$PSXN,23`` records of a Seapath log (module docstring for the format).

    Args:
        path: The log file, plain or xz- or gzip-compressed (``NAV_...txt.xz``;
            :func:`data_io._files.read_file_bytes`).
        epoch: UTC instant of time 0 (timezone-aware). Default: midnight UTC
            of the first record's day, so logs of one day share a time axis.

    Raises:
        DataFormatError: naming the file, the line and the field: an
            unparsable time stamp, a line that is not a sentence or is
            truncated, a checksum that does not match, a ``$PSXN,23`` with
            too few fields, a non-numeric or non-finite value, heave in some
            records but not others, non-increasing or irregular time stamps,
            fewer than 5 records.
    """
    path = Path(path)
    stamps: list[datetime] = []
    values: list[list[float]] = []
    heave_present: list[bool] = []
    lines: list[int] = []
    try:
        text = read_file_bytes(path).decode("ascii")
    except UnicodeDecodeError as error:
        raise DataFormatError(
            f"not ASCII text ({error.reason} at byte {error.start})",
            file=path,
            expected="an ASCII NMEA log",
        ) from None
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        stamp_text, _, sentence = raw.strip().partition(" ")
        stamp = _parse_time(stamp_text, path, number)
        fields = _split_sentence(sentence.strip(), path, number)
        if fields[0] != "PSXN" or len(fields) < 2 or fields[1] != "23":
            continue
        if len(fields) != 6:
            raise DataFormatError(
                f"$PSXN,23 has {len(fields) - 2} data fields",
                file=path,
                line=number,
                field=_PSXN23_FIELDS[min(max(len(fields) - 2, 0), 3)],
                expected="4 fields: roll, pitch, heading, heave",
            )
        record = []
        for name, value_text in zip(_PSXN23_FIELDS, fields[2:]):
            if name == "heave" and value_text.strip() == "":
                record.append(np.nan)
                continue
            value = parse_decimal(value_text)
            if value is None or not np.isfinite(value):
                raise DataFormatError(
                    f"could not parse {value_text!r}",
                    file=path,
                    line=number,
                    field=name,
                    expected="a finite decimal number",
                )
            low, high, unit = _PSXN23_RANGES[name]
            if not low <= value <= high:
                raise DataFormatError(
                    f"{name} {value_text.strip()} {unit} is outside its physical range",
                    file=path,
                    line=number,
                    field=name,
                    expected=f"{name} within [{low:g}, {high:g}] {unit}",
                )
            record.append(value)
        heave_present.append(fields[5].strip() != "")
        stamps.append(stamp)
        values.append(record)
        lines.append(number)
    if len(values) < 5:
        raise DataFormatError(
            f"{len(values)} $PSXN,23 records",
            file=path,
            line=len(text.splitlines()) + 1,
            expected="at least 5 records",
        )
    present = np.array(heave_present)
    if present.any() and not present.all():
        k = int(np.flatnonzero(present != present[0])[0])
        raise DataFormatError(
            "heave is given in some records and missing in others",
            file=path,
            line=lines[k],
            field="heave",
            expected="heave in every record or in none",
        )
    if epoch is None:
        first = stamps[0]
        epoch = datetime(first.year, first.month, first.day, tzinfo=timezone.utc)
    elif epoch.tzinfo is None:
        raise ParameterError("epoch must be timezone-aware (UTC)", name="epoch")
    timestamp = np.array([(stamp - epoch).total_seconds() for stamp in stamps])
    line_array = np.array(lines)
    time = _uniform_time(timestamp, line_array, path)
    data = np.array(values)
    return SeapathLog(
        path=path,
        epoch=epoch,
        timestamp=timestamp,
        time=time,
        roll=data[:, 0] * DEGREES,
        pitch=data[:, 1] * DEGREES,
        heading=np.unwrap(data[:, 2] * DEGREES),
        heave=data[:, 3].copy() if present.all() else None,
        line=line_array,
    )


def seapath_motion(
    log: SeapathLog,
    *,
    cutoffs: SeapathCutoffs = SEAPATH_CUTOFFS,
    heading_reference: float | str = "mean",
) -> ShipMotion:
    """A Seapath log as :class:`ShipMotion` in model conventions (module docstring).

    Angles: eqs. (3.4)-(3.5) from the Seapath's ZYX Euler angles, low-passed
    (``cutoffs.angles``). Angular velocity: O(h^4) differences of the filtered
    angles through the Bryant-rate relation, low-passed
    (``cutoffs.angular_velocity``); angular acceleration: O(h^4) difference of
    that, low-passed with the same cutoff
    (:func:`data_io.ship_motion.fill_derivatives`). Acceleration of the
    measurement point (``deck_point`` = 0): vertical from the heave (sign
    changed to Z up) differentiated twice, each step low-passed
    (``cutoffs.heave``), expressed in the ship frame; surge and sway zero
    (not measured).

    Args:
        log: From :func:`read_seapath`.
        cutoffs: Hz; ``dataclasses.replace(SEAPATH_CUTOFFS, ...)`` to change some.
        heading_reference: The inertial X axis, rad clockwise from true north,
            or ``"mean"`` (the log's circular mean heading).
    """
    try:
        return _seapath_motion(log, cutoffs, heading_reference)
    except DataFormatError as error:  # name the log, and the line of the frame
        if error.file is not None:
            raise
        line = int(log.line[error.frame]) if error.frame is not None and 0 <= error.frame < log.line.size else None
        raise DataFormatError(error.message, file=log.path, line=line, frame=None if line else error.frame,
                              field=error.field, expected=error.expected) from None


def _seapath_motion(log: SeapathLog, cutoffs: SeapathCutoffs, heading_reference) -> ShipMotion:
    """:func:`seapath_motion`; its errors do not name the log yet."""
    h = log.sample_interval
    rate = 1.0 / h
    angles = zyx_euler_to_bryant(log.euler_zyx, heading_reference=heading_reference)
    angles = lowpass(angles, rate, cutoffs.angles)
    vertical = np.zeros(log.time.size)
    if log.has_heave:
        height = lowpass(-log.heave, rate, cutoffs.heave)  # m, up positive
        velocity = lowpass(central_difference(height, h), rate, cutoffs.heave)
        vertical = lowpass(central_difference(velocity, h), rate, cutoffs.heave)
    # a_0P_S = R_0S^T (0, 0, a_z): a_z times the inertial Z axis in S (third row of R_0S)
    acceleration = vertical[:, None] * rotation_ship_to_inertial(angles)[:, 2, :]
    return fill_derivatives(
        log.time,
        angles,
        acceleration,
        angle_cutoffs=None,
        angular_velocity_cutoffs=(cutoffs.angular_velocity,) * 3,
    )


def seapath_time_offset(
    reference: SeapathLog,
    other: SeapathLog,
    *,
    channel: str = "pitch",
    interpolation: str = "spline",
    max_lag: float | None = 30.0,
) -> TimeOffset:
    """Time offset between two Seapath logs by cross-correlation, sub-sample.

    :func:`data_io.sync.estimate_time_offset` on one attitude channel
    (``"roll"``, ``"pitch"`` or ``"heave"``), raw (unfiltered) values on the
    logs' uniform time axes: a sample of ``other`` at its time t matches
    ``reference`` at ``t + offset``.

    Args:
        reference, other: The two logs (different epochs are allowed; ``other``'s
            times are referred to ``reference``'s epoch).
        channel: Which quantity to correlate.
        interpolation: ``"spline"`` (continuous offset) or ``"parabolic"``.
        max_lag: s, search window around 0 (the loggers' clocks agree to
            well within this).
    """
    other_shift = (other.epoch - reference.epoch).total_seconds()  # 0 for one epoch
    if channel not in ("roll", "pitch", "heave"):
        raise ParameterError(f"channel must be 'roll', 'pitch' or 'heave', got {channel!r}", name="channel")
    a, b = getattr(reference, channel), getattr(other, channel)
    if a is None or b is None:
        raise ValueError(f"a log has no {channel}")
    return estimate_time_offset(
        reference.time,
        a,
        other.time + other_shift,
        b,
        max_lag=max_lag,
        interpolation=interpolation,
    )


def write_seapath_log(
    path: str | os.PathLike,
    epoch: datetime,
    time: np.ndarray,
    roll: np.ndarray,
    pitch: np.ndarray,
    heading: np.ndarray,
    heave: np.ndarray | None = None,
    *,
    angle_decimals: int = 2,
    heave_decimals: int = 2,
) -> None:
    """Write ``$PSXN,23`` records as :func:`read_seapath` reads them, completely or not at all.

    One line a record: the logger's UTC time stamp (``epoch`` + ``time``,
    ISO 8601 with microseconds and ``Z``), a space, and the sentence with its
    checksum. Angles in rad are written in degrees (:data:`DEGREES`),
    ``heading`` wrapped to [0, 360); heave in m, positive down (empty when
    None). Lines end with CRLF, as NMEA sentences do.

    The temporary file is read back with :func:`read_seapath` before it
    replaces ``path``: values its reader would refuse (a roll beyond 90
    degrees, time stamps that round to the same microsecond or are
    irregular, fewer than 5 records) are a :class:`DataFormatError` and
    leave ``path`` as it was.

    Args:
        path: The file.
        epoch: UTC instant (timezone-aware) of ``time`` 0.
        time: (N,) s since ``epoch``, increasing.
        roll, pitch, heading: (N,) rad, the sensor's conventions (module docstring).
        heave: (N,) m, positive down, or None.
    """
    if not isinstance(epoch, datetime) or epoch.tzinfo is None:
        raise ParameterError("epoch must be timezone-aware (UTC)", name="epoch")
    for name, decimals in (("angle_decimals", angle_decimals), ("heave_decimals", heave_decimals)):
        if not (isinstance(decimals, (int, np.integer)) and 0 <= decimals <= 9):
            raise ParameterError(f"{decimals!r}", name=name, expected="a whole number of decimals, 0 to 9")
    time = np.asarray(time, dtype=float)
    values = [np.asarray(a, dtype=float) for a in (roll, pitch, heading) + (() if heave is None else (heave,))]
    if time.ndim != 1 or any(a.shape != time.shape for a in values):
        raise ParameterError("time, roll, pitch, heading (and heave) differ in shape", name="time",
                             expected="(N,) arrays of one length")
    for name, array in zip(("time", "roll", "pitch", "heading", "heave"), [time] + values):
        if not (np.isfinite(array).all() and np.abs(array).max(initial=0) <= 1e9):
            raise ParameterError("holds NaN, infinity or a value beyond 1e9", name=name, expected="finite values")
    degrees = [np.asarray(a, dtype=float) / DEGREES for a in (roll, pitch, heading)]
    degrees[2] = np.mod(degrees[2], 360.0)
    heave = None if heave is None else np.asarray(heave, dtype=float)
    start = epoch.astimezone(timezone.utc).replace(tzinfo=None)
    lines = []
    for k in range(time.size):
        stamp = (start + timedelta(microseconds=round(time[k] * 1e6))).isoformat(timespec="microseconds")
        fields = [f"{degrees[0][k]:.{angle_decimals}f}", f"{degrees[1][k]:.{angle_decimals}f}",
                  f"{degrees[2][k]:.{angle_decimals}f}", "" if heave is None else f"{heave[k]:.{heave_decimals}f}"]
        body = "PSXN,23," + ",".join(fields)
        lines.append(f"{stamp}Z ${body}*{nmea_checksum(body):02X}\r\n")
    atomic_write(Path(path), ["".join(lines).encode("ascii")],
                 verify=lambda written: read_seapath(written, epoch=epoch))

