"""The package's physical ranges, and the checks every boundary makes with them.

A file reader, a public function and the command line check each number they
take in the same way: it must parse as a plain decimal (:func:`parse_decimal`),
be finite, and lie inside the stated range of its quantity
(:func:`check_finite_in_range` for data, :func:`check_parameter` for an
argument); a request for memory is bounded before anything is allocated
(:func:`check_count`). Bad data raises :class:`~data_io.errors.DataFormatError`
naming file, line or frame, and field; a bad argument raises
:class:`~data_io.errors.ParameterError` naming it.

The ranges are wide on purpose: they say what is physically impossible (a
ship rolled past 90 degrees has capsized), not what is unusual, so that no
real recording is refused, and they stop the values that would overflow,
allocate without bound or make an integrator stall. Each constant says why
its number is what it is. Units: SI (rad, m, s, kg, N).
"""

from __future__ import annotations

import math
import re
from typing import Mapping

import numpy as np

from data_io.errors import DataFormatError, ParameterError

__all__ = [
    "ANGULAR_ACCELERATION_LIMIT",
    "ANGULAR_VELOCITY_LIMIT",
    "DECK_ACCELERATION_LIMIT",
    "DECK_POINT_LIMIT",
    "FORCE_LIMIT",
    "GRAVITY_LIMIT",
    "HEAVE_LIMIT",
    "MASS_RANGE",
    "MAX_SAMPLES",
    "MOMENT_LIMIT",
    "PITCH_LIMIT",
    "POSITION_LIMIT",
    "ROLL_LIMIT",
    "SAMPLE_RATE_LIMIT",
    "SPECIFIC_FORCE_LIMIT",
    "STATURE_RANGE",
    "TIME_LIMIT",
    "check_count",
    "check_finite_argument",
    "check_finite_in_range",
    "check_parameter",
    "parse_decimal",
]

ROLL_LIMIT = np.pi / 2
"""rad, largest |roll| of a ship: one rolled past 90 degrees has capsized."""

PITCH_LIMIT = np.pi / 2
"""rad, largest |pitch|: Bryant angles are singular at 90 degrees (eq. 4.60), and no
ship afloat pitches near it (a few degrees in heavy seas)."""

HEAVE_LIMIT = 50.0
"""m, largest |heave|: the highest waves measured are about 30 m crest to trough, so a
ship's vertical displacement stays within +-15 m; 50 m leaves room for an offset datum."""

DECK_ACCELERATION_LIMIT = 100.0
"""m/s^2 (about 10 g), largest |component| of a deck point's acceleration without
gravity: slamming of fast craft peaks at a few g; a value beyond this is a unit or
sign mistake, not a sea."""

SPECIFIC_FORCE_LIMIT = DECK_ACCELERATION_LIMIT + 10.0
"""m/s^2, largest |component| of a specific force (accelerometer reading): the deck
acceleration bound plus gravity."""

ANGULAR_VELOCITY_LIMIT = 10.0
"""rad/s (573 deg/s), largest |component| of a ship's angular velocity: ships roll at
a few degrees per second, and ship-motion gyros (the AHRS400's) saturate at 200 deg/s."""

ANGULAR_ACCELERATION_LIMIT = 100.0
"""rad/s^2, largest |component| of a ship's angular acceleration: the angular-velocity
bound reached within 0.1 s."""

FORCE_LIMIT = 1e5
"""N, largest |component| of a force on a foot, a load cell or an insole sensel: the
heaviest body of :data:`MASS_RANGE` (500 kg) on the largest deck acceleration plus
gravity is 5.5e4 N."""

MOMENT_LIMIT = 3e4
"""N m, largest |component| of a moment about a load cell's origin: :data:`FORCE_LIMIT`
at the length of a foot (0.3 m)."""

MASS_RANGE = (1.0, 500.0)
"""kg, a person's body mass: from an infant to beyond the heaviest person recorded."""

STATURE_RANGE = (0.3, 3.0)
"""m, a person's stature: from an infant to beyond the tallest person recorded (2.72 m)."""

GRAVITY_LIMIT = 30.0
"""m/s^2, largest gravity of a model: above Jupiter's 24.8; 0 is allowed for the
gravity-free validation models, a negative value never (gravity acts along -Z)."""

SAMPLE_RATE_LIMIT = 1e4
"""Hz, highest sample rate taken: the instruments record at 1-1000 Hz and a 6-minute
trial at this rate is already 3.6 million samples."""

MAX_SAMPLES = 10_000_000
"""Most samples one series may have (time steps of a trial, points of a resampled
correlation, frames x sensels of an insole), checked before allocating: 27 hours at
100 Hz; 10 million states of a seven-DOF trial take 1.1 GB."""

TIME_LIMIT = 1e10
"""s, largest |time stamp|: 317 years, beyond seconds since 1970 (1.7e9 s)."""

DECK_POINT_LIMIT = 500.0
"""m, largest |coordinate| of a deck point from the ship frame's origin: the longest
ships are 460 m."""

POSITION_LIMIT = 1e3
"""m, largest |coordinate| of a motion-capture position: a capture volume is metres
wide; a kilometre is a unit mistake."""

_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.ASCII | re.IGNORECASE)


def parse_decimal(text: str) -> float | None:
    """The number a field holds, or None when it is not a plain decimal.

    Plain decimal: ASCII digits, one optional sign, point and exponent
    (``-1.5``, ``.5``, ``2e-3``), surrounded by optional white space.
    ``float`` also takes ``1_0`` and Arabic-Indic digits (both read as 10);
    here they are None. ``nan``, ``inf`` and ``infinity`` (any case) parse, so
    that a caller can say "not finite" rather than "not a number".
    """
    text = text.strip()
    if _DECIMAL.fullmatch(text) or _NON_FINITE.fullmatch(text):
        return float(text)
    return None


def _location(where: Mapping | None, lines, frame: int) -> dict:
    location = dict(where or {})
    if lines is not None:
        location["line"] = int(np.asarray(lines)[frame])
    elif "frame" not in location:
        location["frame"] = frame
    return location


def check_finite_in_range(
    values,
    name: str,
    low: float,
    high: float,
    unit: str,
    *,
    where: Mapping | None = None,
    lines=None,
) -> np.ndarray:
    """``values`` as a float array, each finite and within ``[low, high]`` (in ``unit``).

    Args:
        values: Samples, the first axis the frame (any shape).
        name: Field for the message (e.g. ``"roll"``).
        low, high: The range, inclusive.
        unit: Unit of ``values`` and of the range, for the message (``"rad"``).
        where: Location keywords of :class:`~data_io.errors.DataFormatError`
            (``file``, ``line``, ``frame``, ``field``) to add to the message.
        lines: Per frame, its 1-based line in the file (then ``line`` is named
            instead of ``frame``).

    Raises:
        DataFormatError: naming the first offending frame (or line) and the field.
    """
    array = np.asarray(values, dtype=float)
    flat = array.reshape(array.shape[0], -1) if array.ndim > 1 else array.reshape(-1, 1)
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(flat) | (flat < low) | (flat > high)
    rows = np.flatnonzero(bad.any(axis=1))
    if rows.size:
        frame = int(rows[0])
        value = float(flat[frame][bad[frame]][0])
        location = _location(where, lines, frame)
        location.setdefault("field", name)
        what = "is not finite" if not math.isfinite(value) else "is outside its physical range"
        raise DataFormatError(
            f"{name} = {value!r} {unit} {what}", **location,
            expected=f"a finite {name} within [{low:g}, {high:g}] {unit}",
        )  # fmt: skip
    return array


def check_parameter(
    value,
    name: str,
    low: float = -math.inf,
    high: float = math.inf,
    unit: str = "",
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """``value`` as a float, finite and within its range, or a :class:`ParameterError`.

    ``low_open``/``high_open`` exclude the bound itself (``duration`` > 0).
    """
    left, right = "(" if low_open else "[", ")" if high_open else "]"
    unit_text = f" {unit}" if unit else ""
    expected = f"a finite number in {left}{low:g}, {high:g}{right}{unit_text}"
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{value!r} is not a number", name=name, expected=expected)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{value!r} is not a number", name=name, expected=expected) from None
    inside = (number > low if low_open else number >= low) and (number < high if high_open else number <= high)
    if not math.isfinite(number):
        raise ParameterError(f"{number!r} is not finite", name=name, expected=expected)
    if not inside:
        raise ParameterError(f"{number!r}{unit_text} is outside its range", name=name, expected=expected)
    return number


def check_finite_argument(values, name: str, *, columns=None, frame_name: str = "frame") -> np.ndarray:
    """``values`` (an argument: samples, the first axis the frame) as a float array, every one finite.

    Args:
        values: The samples.
        name: The argument (``"result.positions"``).
        columns: Names of the second axis' entries, for the message (a NaN names its column).
        frame_name: What one row is (``"frame"``, ``"sample"``).

    Raises:
        ParameterError: naming the argument, the column and the first frame holding NaN or infinity.
    """
    array = np.asarray(values, dtype=float)
    flat = array.reshape(array.shape[0], -1) if array.ndim > 1 else array.reshape(-1, 1)
    bad = ~np.isfinite(flat)
    rows = np.flatnonzero(bad.any(axis=1))
    if rows.size:
        frame = int(rows[0])
        column = int(np.flatnonzero(bad[frame])[0])
        field = f"[{frame_name} {frame}" + ("" if array.ndim < 2 else f", {columns[column]!r}" if columns is not None
                                            and column < len(columns) else f", column {column}") + "]"
        raise ParameterError(f"{float(flat[frame, column])!r} at {frame_name} {frame}", name=f"{name}{field}",
                             expected=f"finite values in every {frame_name}")
    return array


def check_count(count: float, name: str, limit: float = MAX_SAMPLES, *, what: str = "samples",
                limit_name: str = "data_io.checks.MAX_SAMPLES") -> int:
    """``count`` as an int, at most ``limit`` (the constant ``limit_name``): a resource request
    bounded before allocating.

    Raises:
        ParameterError: ``count`` is not finite or exceeds ``limit``.
    """
    if not (math.isfinite(count) and 0 <= count <= limit):
        raise ParameterError(
            f"asks for {count:.4g} {what}", name=name,
            expected=f"at most {limit:.4g} {what} ({limit_name})",
        )  # fmt: skip
    return int(count)
