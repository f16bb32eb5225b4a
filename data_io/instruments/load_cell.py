"""ATI six-axis load cell under the left foot: file format, frame rotation, filtering (thesis 3.4.1).

Instrument and frames
---------------------
The load cell (ATI, 100 Hz: the software samples at 1000 Hz and averages to
100 Hz) measures the force ``f_LC`` and moment ``m_LC`` that the left foot
applies to it, in the instrument frame LC. The model frame (X forward, Y
port, Z up; here the ship frame S) is LC turned by 135 deg about Z
(Figure 3.15), so, eqs. (3.14)-(3.15)::

    f_MODEL = R_z f_LC,     R_z = [[cos 135, -sin 135, 0],
                                   [sin 135,  cos 135, 0],
                                   [0,        0,       1]]

and the same for the moment. :func:`to_model_frame` applies it.

Sign convention
---------------
This module's force and moment are the *deck's reaction on the left foot*
(the thesis' model frame: ``f_L`` of eqs. (3.28)-(3.33), ``N_L`` of Figure
3.18), so Fz is positive (up, +Z) when the person stands. That is the sense
the insoles' normal force has too. A file may instead hold the foot's action
on the cell (ATI's convention: the load applied to the transducer, Fz
negative when standing on it); :func:`read_load_cell_csv` takes
``force_sign=-1`` for such files and negates force and moment (the
reaction's moment about the cell's origin is minus the action's), so the
recording is always the reaction. A recording whose median Fz, after
``force_sign``, is negative is refused with a
:class:`~data_io.errors.DataFormatError` naming the file and field ``Fz``
(a sign mistake would otherwise surface only as a failed mass estimate).
:func:`write_load_cell_csv` writes the reaction (``force_sign=+1``).

File format (:func:`read_load_cell_csv`, :func:`write_load_cell_csv`)
-----------------------------------------------------------------------
UTF-8 text; optional ``#`` comment lines (a ``# start_time_s = t`` line
gives the recording's start on its own clock, default 0); one header row
of seven names with units in brackets, in the order of Table 3.4 (time is
column 1, then the "Data File Order" 2-7)::

    time (s),Fx (N),Fy (N),Fz (N),Tx (N m),Ty (N m),Tz (N m)

then one comma-separated row per sample. Force units ``N``, ``kN``, ``lbf``;
moment units ``N m``, ``N mm``, ``lbf in``; time ``s`` or ``ms``
(:data:`FORCE_UNITS`, :data:`MOMENT_UNITS`, :data:`TIME_UNITS`): converted
to SI at the boundary. Bad input raises
:class:`~data_io.errors.DataFormatError` naming file, line and field.
"""

from __future__ import annotations

import io
import os
import re
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

from data_io._files import atomic_write, read_file_bytes
from data_io.checks import FORCE_LIMIT, MOMENT_LIMIT, TIME_LIMIT, check_finite_in_range, parse_decimal
from data_io.errors import DataFormatError, ParameterError
from data_io.filtering import LOAD_CELL_CUTOFFS, LoadCellCutoffs, lowpass, sample_interval

__all__ = [
    "COLUMN_NAMES",
    "FORCE_UNITS",
    "LOAD_CELL_ROTATION_DEG",
    "MOMENT_UNITS",
    "TIME_UNITS",
    "LoadCellRecording",
    "filter_load_cell",
    "load_cell_rotation",
    "overlapping_trials",
    "read_load_cell_csv",
    "resample_load_cell",
    "to_model_frame",
    "write_load_cell_csv",
]

LOAD_CELL_ROTATION_DEG = 135.0  # deg about Z, instrument to model frame, eq. (3.15)

COLUMN_NAMES = ("time", "Fx", "Fy", "Fz", "Tx", "Ty", "Tz")  # Table 3.4 data file order
FORCE_UNITS: Mapping[str, float] = MappingProxyType({"N": 1.0, "kN": 1e3, "lbf": 4.4482216152605})
MOMENT_UNITS: Mapping[str, float] = MappingProxyType(
    {"N m": 1.0, "N-m": 1.0, "Nm": 1.0, "N mm": 1e-3, "N-mm": 1e-3, "Nmm": 1e-3,
     "lbf in": 0.1129848290276167, "lbf-in": 0.1129848290276167}
)
TIME_UNITS: Mapping[str, float] = MappingProxyType({"s": 1.0, "ms": 1e-3})

_HEADER_PATTERN = re.compile(r"^\s*([A-Za-z]+)\s*\(([^)]*)\)\s*$")


def load_cell_rotation(degrees: float = LOAD_CELL_ROTATION_DEG) -> np.ndarray:
    """``R_z`` of eq. (3.15): maps a vector in the load-cell frame to the model frame (eq. 3.14)."""
    a = np.deg2rad(degrees)
    return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class LoadCellRecording:
    """Load-cell samples in SI.

    Attributes:
        time: (N,) s on the load cell's own clock, uniform.
        force: (N, 3) N, deck reaction on the foot, Fz up (module docstring).
        moment: (N, 3) N m, about the load cell's origin.
        frame: ``"instrument"`` (as recorded) or ``"model"`` (after eq. 3.14).
        source: File read, if any.
    """

    time: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    frame: str = "instrument"
    source: str | None = None

    def __post_init__(self) -> None:
        time = np.array(self.time, dtype=float, copy=True)
        if time.ndim != 1 or time.size < 2:
            raise DataFormatError(f"time has shape {time.shape}", field="time", expected="(N,), N >= 2")
        sample_interval(time)  # finite, increasing, uniform (names the frame otherwise)
        check_finite_in_range(time, "time", -TIME_LIMIT, TIME_LIMIT, "s")
        for name in ("force", "moment"):
            array = np.array(getattr(self, name), dtype=float, copy=True)
            if array.shape != (time.size, 3):
                raise DataFormatError(f"{name} has shape {array.shape}", field=name,
                                      expected=f"({time.size}, 3)")
            bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
            if bad.size:
                raise DataFormatError(f"{name} holds NaN or infinity", frame=int(bad[0]), field=name,
                                      expected="finite values")
            limit, unit = (FORCE_LIMIT, "N") if name == "force" else (MOMENT_LIMIT, "N m")
            check_finite_in_range(array, name, -limit, limit, unit)
            array.flags.writeable = False
            object.__setattr__(self, name, array)
        if self.frame not in ("instrument", "model"):
            raise ValueError(f"frame must be 'instrument' or 'model', got {self.frame!r}")
        time.flags.writeable = False
        object.__setattr__(self, "time", time)

    @property
    def sample_rate(self) -> float:
        return 1.0 / sample_interval(self.time)

    def __len__(self) -> int:
        return int(self.time.size)


def to_model_frame(recording: LoadCellRecording, *, degrees: float = LOAD_CELL_ROTATION_DEG) -> LoadCellRecording:
    """Eq. (3.14): force and moment rotated by ``R_z`` (eq. 3.15) into the model frame."""
    if recording.frame != "instrument":
        raise ValueError("recording is already in the model frame")
    R = load_cell_rotation(degrees)
    return LoadCellRecording(recording.time, recording.force @ R.T, recording.moment @ R.T,
                             frame="model", source=recording.source)


def filter_load_cell(recording: LoadCellRecording, cutoffs: LoadCellCutoffs = LOAD_CELL_CUTOFFS) -> LoadCellRecording:
    """Per-axis zero-phase low-pass with Table 3.4's cutoffs (optional step, thesis 3.4.1).

    Table 3.4's cutoffs are for the instrument axes, so the recording must
    not have been rotated yet (filter, then :func:`to_model_frame`). The
    thesis found no significant difference with and without this filter.
    """
    if recording.frame != "instrument":
        raise ValueError("Table 3.4's cutoffs are per instrument axis: filter before to_model_frame")
    rate = recording.sample_rate
    return LoadCellRecording(recording.time, lowpass(recording.force, rate, cutoffs.force),
                             lowpass(recording.moment, rate, cutoffs.moment), frame=recording.frame,
                             source=recording.source)


def overlapping_trials(
    recording: LoadCellRecording,
    trials: Sequence[tuple[float, float]],
    *,
    offset: float = 0.0,
) -> list[int]:
    """Indices of the ``(start, stop)`` trials (reference clock, s) that the recording overlaps.

    ``offset`` maps the load cell's clock to the reference clock
    (``t_ref = t + offset``, :mod:`data_io.sync`'s convention).

    Raises:
        DataFormatError: the recording overlaps no trial (wrong clock or wrong file).
    """
    start, stop = recording.time[0] + offset, recording.time[-1] + offset
    hits = [k for k, (a, b) in enumerate(trials) if min(b, stop) > max(a, start)]
    if not hits:
        spans = ", ".join(f"{a:.3f}..{b:.3f}" for a, b in trials)
        raise DataFormatError(
            f"load-cell clock {start:.3f}..{stop:.3f} s (offset {offset:g} s) overlaps no trial ({spans})",
            file=recording.source, field="time",
            expected="a recording that overlaps a trial on the reference clock (check the clock offset)")
    return hits


def resample_load_cell(recording: LoadCellRecording, time: np.ndarray, *, offset: float = 0.0) -> LoadCellRecording:
    """Force and moment linearly interpolated at reference-clock ``time`` (``t_ref = t + offset``).

    Raises:
        DataFormatError: ``time`` reaches outside the recording (no extrapolation).
    """
    time = np.asarray(time, dtype=float)
    own = time - offset
    if own[0] < recording.time[0] - 1e-9 or own[-1] > recording.time[-1] + 1e-9:
        raise DataFormatError(
            f"requested {time[0]:.3f}..{time[-1]:.3f} s; the load cell covers "
            f"{recording.time[0] + offset:.3f}..{recording.time[-1] + offset:.3f} s on that clock",
            file=recording.source, field="time", expected="times within the recording")
    force = np.column_stack([np.interp(own, recording.time, recording.force[:, k]) for k in range(3)])
    moment = np.column_stack([np.interp(own, recording.time, recording.moment[:, k]) for k in range(3)])
    return LoadCellRecording(time, force, moment, frame=recording.frame, source=recording.source)


# ---------------------------------------------------------------------------
# File
# ---------------------------------------------------------------------------


def read_load_cell_csv(path: str | os.PathLike, *, force_sign: int = +1) -> LoadCellRecording:
    """Read the load-cell CSV (module docstring). Returns an instrument-frame recording in SI.

    Args:
        path: The CSV file (plain, or xz- or gzip-compressed: :func:`data_io._files.read_file_bytes`).
        force_sign: +1 when the file holds the deck's reaction on the foot
            (Fz up when standing; the module's convention), -1 when it holds
            the foot's action on the cell (ATI's convention): force and
            moment are multiplied by it.

    Raises:
        DataFormatError: naming file, line and column (``Fz``, not
            ``force``) of the first bad value; or file and field ``Fz`` when
            the median vertical force, after ``force_sign``, is negative.
        ValueError: ``force_sign`` is not +1 or -1.
    """
    if force_sign not in (1, -1):
        raise ParameterError(f"force_sign must be +1 or -1, got {force_sign!r}", name="force_sign")
    path = Path(path)
    try:
        text = read_file_bytes(path).decode("utf-8")
    except UnicodeDecodeError as error:
        raise DataFormatError(f"not UTF-8 text: {error}", file=path, expected="a load-cell CSV") from None
    lines = text.splitlines()
    if text and not text.endswith(("\n", "\r")):
        raise DataFormatError("the last line has no line end: the file was cut short (its last number may be cut "
                              "too)", file=path, line=len(lines), expected="complete lines, each ending in a line break")
    start_time = 0.0
    start_line = None
    header_index = None
    for index, line in enumerate(lines):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            key, sep, value = stripped[1:].partition("=")
            if sep and key.strip() == "start_time_s":
                if start_line is not None:
                    raise DataFormatError(f"start_time_s is given twice (also on line {start_line})", file=path,
                                          line=index + 1, field="start_time_s", expected="one start_time_s line")
                start_line = index + 1
                start_time = parse_decimal(value)
                if start_time is None or not abs(start_time) <= TIME_LIMIT:
                    raise DataFormatError(f"could not parse {value.strip()!r}", file=path, line=index + 1,
                                          field="start_time_s", expected="a finite number of seconds")
            continue
        header_index = index
        break
    if header_index is None:
        raise DataFormatError("no header row", file=path, line=len(lines) + 1,
                              expected="time (s),Fx (N),Fy (N),Fz (N),Tx (N m),Ty (N m),Tz (N m)")
    names = [name.strip() for name in lines[header_index].split(",")]
    if len(names) != len(COLUMN_NAMES):
        raise DataFormatError(f"{len(names)} columns in the header", file=path, line=header_index + 1,
                              expected=f"{len(COLUMN_NAMES)}: " + ", ".join(COLUMN_NAMES))
    factors = []
    for k, (name, want) in enumerate(zip(names, COLUMN_NAMES)):
        match = _HEADER_PATTERN.match(name)
        if match is None or match.group(1) != want:
            raise DataFormatError(f"column {k + 1} is {name!r}", file=path, line=header_index + 1,
                                  field=want, expected=f"'{want} (<unit>)' (Table 3.4 order)")
        unit = " ".join(match.group(2).split())
        table = TIME_UNITS if k == 0 else FORCE_UNITS if k <= 3 else MOMENT_UNITS
        if unit not in table:
            raise DataFormatError(f"unit {unit!r} not known", file=path, line=header_index + 1, field=want,
                                  expected="one of " + ", ".join(table))
        factors.append(table[unit])
    # The data rows and the source line (1-based) of each: blank lines, comment lines and
    # trailing "# ..." comments are skipped, so row k is not always line header + 2 + k.
    rows = [(index, line.split("#", 1)[0])
            for index, line in enumerate(lines[header_index + 1:], start=header_index + 2)
            if line.split("#", 1)[0].strip()]
    if not rows:
        raise DataFormatError("no data rows", file=path, line=header_index + 2, expected="samples")
    row_lines = [index for index, _ in rows]
    try:
        data = np.loadtxt(io.StringIO("\n".join(text for _, text in rows)), delimiter=",", ndmin=2)
    except ValueError:
        data = None
    if data is None or data.shape != (len(rows), len(COLUMN_NAMES)):
        for index, text in rows:
            fields = text.split(",")
            if len(fields) != len(COLUMN_NAMES):
                raise DataFormatError(f"{len(fields)} fields", file=path, line=index,
                                      expected="7 comma-separated numbers")
            for name, value in zip(COLUMN_NAMES, fields):
                if parse_decimal(value) is None:
                    raise DataFormatError(f"could not parse {value.strip()!r}", file=path, line=index,
                                          field=name, expected="a decimal number")
        raise DataFormatError("could not read the data rows", file=path, line=row_lines[0],
                              expected="7 comma-separated numbers per row")
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        row, column = (int(k) for k in bad[0])
        raise DataFormatError(f"NaN or infinity ({data[row, column]!r})", file=path, line=row_lines[row],
                              field=COLUMN_NAMES[column], expected="a finite number")
    data = data * np.array(factors)  # to s, N, N m
    data[:, 1:] *= force_sign  # to the deck's reaction on the foot
    for column, (name, limit, unit) in enumerate((("time", TIME_LIMIT, "s"), *((c, FORCE_LIMIT, "N") for c in
                                                  COLUMN_NAMES[1:4]), *((c, MOMENT_LIMIT, "N m") for c in COLUMN_NAMES[4:]))):
        check_finite_in_range(data[:, column], name, -limit, limit, unit, where={"file": path}, lines=row_lines)
    try:
        recording = LoadCellRecording(start_time + data[:, 0], data[:, 1:4], data[:, 4:7], source=str(path))
    except DataFormatError as error:
        line = None if error.frame is None else row_lines[error.frame]
        raise DataFormatError(error.message, file=path, line=line, field=error.field,
                              expected=error.expected) from None
    median_fz = float(np.median(recording.force[:, 2]))
    if median_fz < 0:
        raise DataFormatError(
            f"the vertical force is negative (median Fz {median_fz:.6g} N with force_sign={force_sign:+d}): "
            f"the file seems to hold the foot's action on the cell; read it with "
            f"force_sign={-force_sign}", file=path, field="Fz",
            expected="the deck's reaction on the foot, Fz up (median > 0) when standing")
    return recording


def write_load_cell_csv(path: str | os.PathLike, recording: LoadCellRecording, *,
                        float_format: str | Sequence[str] = "%.6f") -> None:
    """Write the load-cell CSV in SI (module docstring), completely or not at all (temp file + os.replace).

    Only instrument-frame recordings are written: the file is what the
    instrument records. The temporary file is read back with
    :func:`read_load_cell_csv` before it replaces ``path`` (a ``float_format``
    too coarse for the time stamps, a recording the reader would refuse, is a
    :class:`~data_io.errors.DataFormatError` and leaves ``path`` as it was); a
    symbolic link at ``path`` is refused.

    ``float_format``: one ``%`` format for every column, or seven (time, Fx,
    Fy, Fz, Tx, Ty, Tz) to write each to its own resolution.
    """
    if recording.frame != "instrument":
        raise ValueError("write the instrument-frame recording (the file holds what the load cell records)")
    median_fz = float(np.median(recording.force[:, 2]))
    if median_fz < 0:
        raise DataFormatError(f"the median vertical force is {median_fz:.6g} N; read_load_cell_csv would refuse "
                              "the file", file=recording.source, field="Fz",
                              expected="the deck's reaction on the foot, Fz up (median > 0)")
    path = Path(path)
    buffer = io.StringIO()
    buffer.write("# shipbalance load-cell recording (ATI six-axis, instrument frame, SI)\n")
    buffer.write(f"# start_time_s = {float(recording.time[0])!r}\n")
    buffer.write("time (s),Fx (N),Fy (N),Fz (N),Tx (N m),Ty (N m),Tz (N m)\n")
    data = np.column_stack([recording.time - recording.time[0], recording.force, recording.moment])
    np.savetxt(buffer, data, fmt=float_format if isinstance(float_format, str) else list(float_format),
               delimiter=",")
    atomic_write(path, [buffer.getvalue().encode("utf-8")], verify=read_load_cell_csv)
