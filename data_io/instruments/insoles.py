"""Tekscan F-Scan pressure insoles: file format, calibration, masks and force centres (thesis 3.4.3-3.4.6).

Instrument
----------
Each insole is a grid of ``rows x cols`` sensels (F-Scan: 60 x 21, pitch
about 5 mm; thesis section 3.4.4) sampled at 100 Hz. A sensel reads the
normal (deck-normal) force on its area. Insoles are trimmed to the shoe, so
sensels outside the trimmed outline are *blank*: Tekscan writes ``B`` for
them.

Insole grid and foot frame
--------------------------
Sensel ``(r, c)`` is row ``r``, column ``c`` of a frame as the file lists it,
plotted as the thesis plots insoles (Figures 3.29-3.33): seen from above,
toes up, origin above the top left of the foot. Row 0 is the toe end, rows
increase towards the heel; columns increase towards the person's right,
for both feet.

Tekscan's ``MIRROR_ROW`` and ``MIRROR_COL`` header keys say that the
software mirrored the sensor's rows or columns, but not whether the values
written are the mirrored view or the sensor's own order, so the flip to undo
(if any) is ambiguous. :func:`read_tekscan_ascii` therefore reads files where
they are absent or 0 and refuses a file where either is 1 with a
:class:`~data_io.errors.DataFormatError` naming the key: export such a file
again without mirroring.

The *foot frame* F (section 3.5) has its origin at the ankle, x_F towards
the toe, y_F to the person's left, z_F along the deck normal. With the ankle
at fractional grid position ``(row_a, col_a)`` (:class:`AnkleLocation`), the
centre of sensel ``(r, c)`` is at::

    x_F = (row_a - r) * row_spacing        y_F = (col_a - c) * col_spacing

:func:`sensel_centres` returns these for the whole grid.

File format (:func:`read_tekscan_ascii`, :func:`write_tekscan_ascii`)
-----------------------------------------------------------------------
Tekscan's ASCII export: a header of ``KEY value [unit]`` lines, e.g.::

    ROWS 60
    COLS 21
    ROW_SPACING 0.508 cm
    COL_SPACING 0.508 cm
    SENSEL_AREA 0.258064 cm2        (optional; default ROW_SPACING x COL_SPACING)
    SECONDS_PER_FRAME 0.01
    UNITS KPa
    START_FRAME 1
    END_FRAME 36000
    ASCII_DATA @@

then, for each frame, a line ``Frame N`` followed by ROWS lines of COLS
comma-separated values (``B`` for a blank sensel); blank lines between
frames and CRLF line ends are accepted. Required keys: ROWS, COLS,
ROW_SPACING, COL_SPACING, SECONDS_PER_FRAME, UNITS, START_FRAME, END_FRAME.

Units are converted at the file boundary, by name (:data:`PRESSURE_UNITS`,
:data:`FORCE_UNITS`): pressures (``KPa``, ``MPa``, ``Pa``, ``PSI``,
``mmHg``) become Pa and then newtons per sensel (times the sensel area in
m^2); forces (``N``, ``lbf``) become newtons per sensel; ``Raw`` (the
uncalibrated counts the sea-trial insoles gave, section 3.4.3) stays in
counts. Inside the package a recording holds :attr:`InsoleRecording.values`:
N per sensel, or counts for raw data. Spacings are in m.

Bad input raises :class:`~data_io.errors.DataFormatError` naming the file,
line and field: a required key missing or unparseable, a header that
contradicts itself (END_FRAME before START_FRAME, SENSEL_AREA not ROW_SPACING
x COL_SPACING), MIRROR_ROW or MIRROR_COL other than 0, a row without COLS values (ROWS x COLS not matching the
lines), a frame cut short, a frame count other than END_FRAME - START_FRAME
+ 1, a value that does not parse, and a negative pressure.

Reading is one compiled pass over the bytes (numba), 1-2 s for a
6-minute, 36,000-frame recording (``benchmarks/insole_read.py``).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Sequence

import numba
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from data_io._files import _atomic_write
from data_io.errors import DataFormatError

__all__ = [
    "ANKLE_FROM_HEEL_FRACTION",
    "F_SCAN_COLS",
    "F_SCAN_ROWS",
    "F_SCAN_SPACING",
    "FORCE_UNITS",
    "MIRROR_HEADER_KEYS",
    "PRESSURE_UNITS",
    "REQUIRED_HEADER_KEYS",
    "SENSEL_AREA_RTOL",
    "AnkleLocation",
    "ForceCentre",
    "InsoleCalibration",
    "InsoleOutline",
    "InsoleRecording",
    "apply_calibration",
    "calibrate_insole",
    "calibrate_trials",
    "estimate_ankle_location",
    "fill_convex_hull",
    "force_centre",
    "insole_mask",
    "insole_outline",
    "plot_mask_hull",
    "read_tekscan_ascii",
    "sensel_centres",
    "summed_pressure_map",
    "suppress_stuck_sensels",
    "synthetic_footprint",
    "synthetic_insole_recording",
    "write_tekscan_ascii",
]

F_SCAN_ROWS = 60  # sensels along the foot, thesis section 3.4.4
F_SCAN_COLS = 21  # sensels across the foot, thesis section 3.4.4
F_SCAN_SPACING = 5.08e-3  # m, sensel pitch ("approximately 5 mm", section 3.4.4; Tekscan 0.508 cm)

PRESSURE_UNITS: Mapping[str, float] = MappingProxyType(
    {"kpa": 1e3, "mpa": 1e6, "pa": 1.0, "psi": 6894.757293168361, "mmhg": 133.322387415}
)
"""Pa per unit, keyed by the lower-cased UNITS value."""

FORCE_UNITS: Mapping[str, float] = MappingProxyType({"n": 1.0, "lbf": 4.4482216152605})
"""N per unit (force per sensel), keyed by the lower-cased UNITS value."""

RAW_UNITS = frozenset({"raw"})
_LENGTH_UNITS = MappingProxyType({"mm": 1e-3, "millimeters": 1e-3, "cm": 1e-2, "centimeters": 1e-2,
                                  "m": 1.0, "meters": 1.0})
_AREA_UNITS = MappingProxyType({"mm2": 1e-6, "cm2": 1e-4, "m2": 1.0, "sq_mm": 1e-6, "sq_cm": 1e-4})

REQUIRED_HEADER_KEYS = (
    "ROWS", "COLS", "ROW_SPACING", "COL_SPACING", "SECONDS_PER_FRAME", "UNITS",
    "START_FRAME", "END_FRAME",
)  # fmt: skip

MIRROR_HEADER_KEYS = ("MIRROR_ROW", "MIRROR_COL")
"""Header keys that must be absent or 0 (module docstring, "Insole grid and foot frame")."""

SENSEL_AREA_RTOL = 0.05
"""SENSEL_AREA must be within 5 % of ROW_SPACING x COL_SPACING, or the header contradicts itself."""

_TILT_ITERATIONS = 6  # Newton steps of synthetic_insole_recording's tilt

ANKLE_FROM_HEEL_FRACTION = 0.20
"""Default ankle position along the foot, as a fraction of the footprint's length from the heel.

Thesis section 3.4.5 puts the ankle "approximately just in front of the heel" and
read it manually off contour plots; this default (the ankle joint centre is about
a fifth of the foot length in front of the heel in adult anthropometry) is an
assumption for when no manual location is given."""


# ---------------------------------------------------------------------------
# The recording
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class InsoleRecording:
    """One insole's frames, in SI (module docstring for the grid convention).

    Attributes:
        values: (frames, rows, cols) force on each sensel, N; raw counts when
            ``unit == "raw"``. Blank sensels hold 0. Read-only.
        valid: (rows, cols) bool, False for blank (``B``) sensels. Read-only.
        frame_numbers: (frames,) Tekscan frame numbers (START_FRAME..END_FRAME).
        seconds_per_frame: s.
        row_spacing: m, pitch along the foot (between rows).
        col_spacing: m, pitch across the foot (between columns).
        sensel_area: m^2.
        unit: ``"N"`` (values are forces) or ``"raw"`` (uncalibrated counts).
        header: Every header key and its raw text value, as in the file.
        source: The file read, if any.
    """

    values: np.ndarray
    valid: np.ndarray
    frame_numbers: np.ndarray
    seconds_per_frame: float
    row_spacing: float
    col_spacing: float
    sensel_area: float
    unit: str = "N"
    header: Mapping[str, str] = field(default_factory=dict)
    source: str | None = None

    def __post_init__(self) -> None:
        values = np.array(self.values, dtype=float, copy=True)
        if values.ndim != 3:
            raise DataFormatError(f"values has shape {values.shape}", field="values",
                                  expected="(frames, rows, cols)")
        valid = np.array(self.valid, dtype=bool, copy=True)
        if valid.shape != values.shape[1:]:
            raise DataFormatError(f"valid has shape {valid.shape}", field="valid",
                                  expected=f"{values.shape[1:]}")
        if not np.isfinite(values).all():
            frame = int(np.argwhere(~np.isfinite(values))[0][0])
            raise DataFormatError("values hold NaN or infinity", frame=frame, field="values",
                                  expected="finite sensel values")
        if (values < 0).any():
            f, r, c = (int(x) for x in np.argwhere(values < 0)[0])
            raise DataFormatError(f"negative sensel value {float(values[f, r, c])!r} at row {r}, column {c}",
                                  frame=f, field="values", expected="values >= 0")
        values[:, ~valid] = 0.0
        frames = np.array(self.frame_numbers, dtype=np.int64, copy=True)
        if frames.shape != (values.shape[0],):
            raise DataFormatError(f"frame_numbers has shape {frames.shape}", field="frame_numbers",
                                  expected=f"({values.shape[0]},)")
        if self.unit not in ("N", "raw"):
            raise ValueError(f"unit must be 'N' or 'raw', got {self.unit!r}")
        for name in ("seconds_per_frame", "row_spacing", "col_spacing", "sensel_area"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0):
                raise DataFormatError(f"{name} is {value!r}", field=name, expected="a positive number")
            object.__setattr__(self, name, value)
        for array in (values, valid, frames):
            array.flags.writeable = False
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "frame_numbers", frames)
        object.__setattr__(self, "header", MappingProxyType(dict(self.header)))

    @property
    def frame_count(self) -> int:
        return int(self.values.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the grid."""
        return (int(self.values.shape[1]), int(self.values.shape[2]))

    @property
    def time(self) -> np.ndarray:
        """(frames,) s on the insole's clock: ``(frame_number - first frame number) * seconds_per_frame``."""
        return (self.frame_numbers - self.frame_numbers[0]) * self.seconds_per_frame

    @property
    def sample_rate(self) -> float:
        return 1.0 / self.seconds_per_frame

    def total(self) -> np.ndarray:
        """(frames,) summed sensel values: the foot's normal force, N (counts if raw)."""
        return self.values.sum(axis=(1, 2))

    def pressure(self) -> np.ndarray:
        """(frames, rows, cols) pressure, Pa (only for ``unit == "N"``)."""
        if self.unit != "N":
            raise ValueError("raw counts have no pressure; calibrate first")
        return self.values / self.sensel_area


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

# Kernel status codes.
_OK, _BAD_TOKEN, _TOO_FEW, _TOO_MANY, _CUT_SHORT, _EXTRA_FRAME, _NO_FRAME_LINE, _FEW_FRAMES = range(8)
_FRAME_LINE = re.compile(r"^frame\s+\d+", re.IGNORECASE)
_BLANK = -1.0  # marker of a 'B' token in the kernel's output (values are checked >= 0 otherwise)


@numba.njit(cache=True)
def _parse_frames(buf, rows, cols, n_frames, values, frame_numbers, frame_lines):
    """Parse ``Frame N`` blocks from ``buf`` (uint8). Returns (status, line, frame, row, col).

    ``line`` is 1-based within ``buf``. 'B'/'b' tokens are written as _BLANK.
    """
    n = buf.size
    pos = 0
    line = 1
    frame = 0
    while True:
        # skip blank lines and whitespace
        while pos < n and (buf[pos] == 32 or buf[pos] == 9 or buf[pos] == 13 or buf[pos] == 10):
            if buf[pos] == 10:
                line += 1
            pos += 1
        if pos >= n:
            break
        # expect "Frame"
        if not (pos + 5 <= n and (buf[pos] == 70 or buf[pos] == 102) and buf[pos + 1] == 114
                and buf[pos + 2] == 97 and buf[pos + 3] == 109 and buf[pos + 4] == 101):
            return _NO_FRAME_LINE, line, frame, 0, 0
        if frame >= n_frames:
            return _EXTRA_FRAME, line, frame, 0, 0
        pos += 5
        while pos < n and (buf[pos] == 32 or buf[pos] == 9):
            pos += 1
        number = 0
        digits = 0
        while pos < n and 48 <= buf[pos] <= 57:
            number = number * 10 + (buf[pos] - 48)
            digits += 1
            pos += 1
        if digits == 0:
            return _NO_FRAME_LINE, line, frame, 0, 0
        frame_numbers[frame] = number
        frame_lines[frame] = line
        while pos < n and buf[pos] != 10:
            pos += 1
        pos += 1
        line += 1
        for r in range(rows):
            # a row must start here: not EOF, not a blank line, not the next "Frame"
            p = pos
            while p < n and (buf[p] == 32 or buf[p] == 9 or buf[p] == 13):
                p += 1
            if p >= n or buf[p] == 10 or buf[p] == 70 or buf[p] == 102:
                return _CUT_SHORT, line, frame, r, 0
            pos = p
            c = 0
            while True:
                # one token
                while pos < n and (buf[pos] == 32 or buf[pos] == 9):
                    pos += 1
                if pos >= n or buf[pos] == 10 or buf[pos] == 13:
                    # empty token at the end of a line: a trailing comma is tolerated
                    break
                if c >= cols:
                    return _TOO_MANY, line, frame, r, c
                ch = buf[pos]
                if ch == 66 or ch == 98:  # 'B' / 'b'
                    values[frame, r, c] = _BLANK
                    pos += 1
                else:
                    sign = 1.0
                    if ch == 45:
                        sign = -1.0
                        pos += 1
                    elif ch == 43:
                        pos += 1
                    mantissa = 0.0
                    nd = 0
                    while pos < n and 48 <= buf[pos] <= 57:
                        mantissa = mantissa * 10.0 + (buf[pos] - 48)
                        nd += 1
                        pos += 1
                    scale = 0
                    if pos < n and buf[pos] == 46:
                        pos += 1
                        while pos < n and 48 <= buf[pos] <= 57:
                            mantissa = mantissa * 10.0 + (buf[pos] - 48)
                            nd += 1
                            scale -= 1
                            pos += 1
                    if nd == 0:
                        return _BAD_TOKEN, line, frame, r, c
                    if pos < n and (buf[pos] == 101 or buf[pos] == 69):
                        pos += 1
                        esign = 1
                        if pos < n and (buf[pos] == 45 or buf[pos] == 43):
                            if buf[pos] == 45:
                                esign = -1
                            pos += 1
                        ev = 0
                        ed = 0
                        while pos < n and 48 <= buf[pos] <= 57:
                            ev = ev * 10 + (buf[pos] - 48)
                            ed += 1
                            pos += 1
                        if ed == 0:
                            return _BAD_TOKEN, line, frame, r, c
                        scale += esign * ev
                    if scale < 0:
                        values[frame, r, c] = sign * mantissa / 10.0 ** (-scale)
                    else:
                        values[frame, r, c] = sign * mantissa * 10.0 ** scale
                c += 1
                while pos < n and (buf[pos] == 32 or buf[pos] == 9):
                    pos += 1
                if pos < n and buf[pos] == 44:  # ','
                    pos += 1
                    continue
                if pos >= n or buf[pos] == 10 or buf[pos] == 13:
                    break
                return _BAD_TOKEN, line, frame, r, c
            if c < cols:
                return _TOO_FEW, line, frame, r, c
            while pos < n and buf[pos] != 10:
                pos += 1
            pos += 1
            line += 1
        frame += 1
    if frame < n_frames:
        return _FEW_FRAMES, line, frame, 0, 0
    return _OK, line, frame, 0, 0


def _header_number(header, lines, key, path, kind=float, unit_table=None):
    """Value (and SI factor when ``unit_table`` is given) of header ``key``."""
    if key not in header:
        raise DataFormatError(f"header has no {key} line", file=path, field=key,
                              expected=f"a '{key} <value>' line before the first 'Frame'")
    text = header[key]
    parts = text.replace(",", " ").split()
    try:
        number = kind(parts[0])
    except (ValueError, IndexError):
        raise DataFormatError(f"could not parse {text!r}", file=path, line=lines[key], field=key,
                              expected="a number" if kind is float else "an integer") from None
    if unit_table is None:
        return number, 1.0
    unit = parts[1].lower() if len(parts) > 1 else ""
    if unit not in unit_table:
        raise DataFormatError(f"unit {unit or '(none)'!r} not known", file=path, line=lines[key],
                              field=key, expected="one of " + ", ".join(sorted(unit_table)))
    return number, unit_table[unit]


def read_tekscan_ascii(path: str | os.PathLike) -> InsoleRecording:
    """Read a Tekscan F-Scan ASCII export (format in the module docstring).

    Returns:
        An :class:`InsoleRecording` with values in N per sensel (pressures
        times the sensel area), or raw counts for ``UNITS Raw``.

    Raises:
        DataFormatError: naming the file, line and field of the first problem
            (see the module docstring for the list).
    """
    path = Path(path)
    data = path.read_bytes()
    # header: every line before the first one starting with "Frame"
    header: dict[str, str] = {}
    lines: dict[str, int] = {}
    pos = 0
    line_number = 0
    while pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        text = data[pos:end].decode("latin-1").strip()
        line_number += 1
        if _FRAME_LINE.match(text):
            break
        pos = end + 1
        if text:
            parts = text.split(None, 1)
            key = parts[0].rstrip(":").upper()
            value = parts[1].strip() if len(parts) > 1 else ""
            if key in header and header[key] != value and key in REQUIRED_HEADER_KEYS + MIRROR_HEADER_KEYS:
                raise DataFormatError(f"{key} is given twice: {header[key]!r} (line {lines[key]}) and {value!r}",
                                      file=path, line=line_number, field=key,
                                      expected=f"one value of {key}")
            if key not in header:
                header[key] = value
                lines[key] = line_number
    else:
        raise DataFormatError("no 'Frame' line: the file holds no frames", file=path,
                              line=line_number + 1, expected="'Frame <number>' after the header")
    first_frame_line = line_number
    for key in MIRROR_HEADER_KEYS:
        if key not in header:
            continue
        flag = header[key].split()[0] if header[key].split() else ""
        if flag == "1":
            raise DataFormatError(
                f"{key} 1: the grid is mirrored, and whether the values are listed mirrored or in the "
                f"sensor's order is ambiguous", file=path, line=lines[key], field=key,
                expected=f"{key} 0 or no {key} line (export the recording again without mirroring)")
        if flag != "0":
            raise DataFormatError(f"could not parse {header[key]!r}", file=path, line=lines[key], field=key,
                                  expected="0 (1, mirrored, is refused)")
    rows, _ = _header_number(header, lines, "ROWS", path, int)
    cols, _ = _header_number(header, lines, "COLS", path, int)
    if rows <= 0 or cols <= 0:
        raise DataFormatError(f"ROWS x COLS is {rows} x {cols}", file=path, line=lines["ROWS"],
                              field="ROWS", expected="positive integers")
    row_spacing, k_row = _header_number(header, lines, "ROW_SPACING", path, float, _LENGTH_UNITS)
    col_spacing, k_col = _header_number(header, lines, "COL_SPACING", path, float, _LENGTH_UNITS)
    row_spacing *= k_row  # m
    col_spacing *= k_col  # m
    seconds_per_frame, _ = _header_number(header, lines, "SECONDS_PER_FRAME", path, float)
    for key, value in (("ROW_SPACING", row_spacing), ("COL_SPACING", col_spacing),
                       ("SECONDS_PER_FRAME", seconds_per_frame)):
        if not (np.isfinite(value) and value > 0):
            raise DataFormatError(f"{key} is {value!r}", file=path, line=lines[key], field=key,
                                  expected="a positive number")
    if "UNITS" not in header:
        _header_number(header, lines, "UNITS", path)  # raises "no UNITS line"
    units_text = header["UNITS"].split()[0] if header["UNITS"].split() else ""
    units = units_text.lower()
    if units not in PRESSURE_UNITS and units not in FORCE_UNITS and units not in RAW_UNITS:
        raise DataFormatError(f"UNITS {units_text!r} not known", file=path, line=lines["UNITS"],
                              field="UNITS", expected="a pressure (KPa, MPa, Pa, PSI, mmHg), "
                              "a force (N, lbf) or Raw")
    start, _ = _header_number(header, lines, "START_FRAME", path, int)
    stop, _ = _header_number(header, lines, "END_FRAME", path, int)
    if stop < start:
        raise DataFormatError(f"END_FRAME {stop} is before START_FRAME {start}", file=path,
                              line=lines["END_FRAME"], field="END_FRAME",
                              expected=f"END_FRAME >= START_FRAME = {start}")
    nominal_area = row_spacing * col_spacing
    if "SENSEL_AREA" in header:
        sensel_area, k_area = _header_number(header, lines, "SENSEL_AREA", path, float, _AREA_UNITS)
        sensel_area *= k_area  # m^2
        if abs(sensel_area - nominal_area) > SENSEL_AREA_RTOL * nominal_area:
            raise DataFormatError(
                f"SENSEL_AREA {sensel_area:.6g} m^2 contradicts ROW_SPACING x COL_SPACING = "
                f"{nominal_area:.6g} m^2", file=path, line=lines["SENSEL_AREA"], field="SENSEL_AREA",
                expected=f"within {SENSEL_AREA_RTOL:.0%} of ROW_SPACING x COL_SPACING")
    else:
        sensel_area = nominal_area
    n_frames = stop - start + 1

    buf = np.frombuffer(data, dtype=np.uint8, offset=pos)
    values = np.zeros((n_frames, rows, cols))
    frame_numbers = np.zeros(n_frames, dtype=np.int64)
    frame_lines = np.zeros(n_frames, dtype=np.int64)
    status, line, frame, row, col = _parse_frames(buf, rows, cols, n_frames, values, frame_numbers,
                                                  frame_lines)
    line = first_frame_line - 1 + int(line)
    if status != _OK:
        raise _kernel_error(status, path, line, int(frame), int(row), int(col), rows, cols, n_frames,
                            start, stop)
    expected_numbers = np.arange(start, stop + 1)
    bad = np.flatnonzero(frame_numbers != expected_numbers)
    if bad.size:
        k = int(bad[0])
        raise DataFormatError(f"frame number {frame_numbers[k]} out of sequence", file=path,
                              line=first_frame_line - 1 + int(frame_lines[k]), frame=k, field="Frame",
                              expected=f"Frame {expected_numbers[k]}")
    blank = values == _BLANK
    valid = ~blank[0]
    if blank.any() and not (blank == blank[0]).all():
        f, r, c = (int(x) for x in np.argwhere(blank != blank[0])[0])
        raise DataFormatError(f"sensel at row {r}, column {c} is blank in one frame and not in another",
                              file=path, line=first_frame_line - 1 + int(frame_lines[f]) + 1 + r,
                              frame=f, field="values", expected="the same blank (B) sensels in every frame")
    values[blank] = 0.0
    if (values < 0).any():
        f, r, c = (int(x) for x in np.argwhere(values < 0)[0])
        raise DataFormatError(
            f"negative pressure {float(values[f, r, c])!r} {units_text} at row {r}, column {c}", file=path,
            line=first_frame_line - 1 + int(frame_lines[f]) + 1 + r, frame=f, field="values",
            expected="values >= 0 (insoles measure compression only)")
    # units at the boundary: to N per sensel, or raw counts
    if units in PRESSURE_UNITS:
        values *= PRESSURE_UNITS[units] * sensel_area  # unit -> Pa -> N per sensel
        unit = "N"
    elif units in FORCE_UNITS:
        values *= FORCE_UNITS[units]  # unit -> N per sensel
        unit = "N"
    else:
        unit = "raw"
    return InsoleRecording(values=values, valid=valid, frame_numbers=frame_numbers,
                           seconds_per_frame=seconds_per_frame, row_spacing=row_spacing,
                           col_spacing=col_spacing, sensel_area=sensel_area, unit=unit, header=header,
                           source=str(path))


def _kernel_error(status, path, line, frame, row, col, rows, cols, n_frames, start, stop):
    if status == _BAD_TOKEN:
        return DataFormatError(f"could not parse the value at row {row}, column {col}", file=path,
                               line=line, frame=frame, field="values",
                               expected="a decimal number or B, comma-separated")
    if status == _TOO_FEW:
        return DataFormatError(f"row {row} has {col} values; header says COLS {cols}", file=path,
                               line=line, frame=frame, field="COLS",
                               expected=f"{cols} comma-separated values per line (ROWS x COLS = {rows} x {cols})")
    if status == _TOO_MANY:
        return DataFormatError(f"row {row} has more than {cols} values; header says COLS {cols}",
                               file=path, line=line, frame=frame, field="COLS",
                               expected=f"{cols} comma-separated values per line (ROWS x COLS = {rows} x {cols})")
    if status == _CUT_SHORT:
        return DataFormatError(f"frame cut short: {row} of {rows} rows", file=path, line=line,
                               frame=frame, field="ROWS",
                               expected=f"{rows} lines of values after each 'Frame' line")
    if status == _EXTRA_FRAME:
        return DataFormatError(f"more frames than START_FRAME {start} .. END_FRAME {stop}", file=path,
                               line=line, frame=frame, field="END_FRAME",
                               expected=f"{n_frames} frames")
    if status == _NO_FRAME_LINE:
        return DataFormatError("expected a 'Frame <number>' line (too many rows in the previous frame?)",
                               file=path, line=line, frame=frame, field="ROWS",
                               expected=f"'Frame <number>' after every {rows} rows")
    if status == _FEW_FRAMES:
        return DataFormatError(f"file ends after {frame} frames", file=path, line=line, frame=frame,
                               field="END_FRAME",
                               expected=f"{n_frames} frames (START_FRAME {start} .. END_FRAME {stop})")
    return DataFormatError(f"parser status {status}", file=path, line=line)


# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------


@numba.njit(cache=True)
def _format_frames(counts, valid, frame_numbers, decimals, out, newline_crlf):
    """Write scaled integer ``counts`` (value * 10**decimals) as ``Frame`` blocks into ``out``; returns length."""
    n_frames, rows, cols = counts.shape
    pos = 0
    digits = np.empty(24, dtype=np.uint8)
    for f in range(n_frames):
        for ch in (70, 114, 97, 109, 101, 32):  # "Frame "
            out[pos] = ch
            pos += 1
        number = frame_numbers[f]
        k = 0
        while True:
            digits[k] = 48 + number % 10
            number //= 10
            k += 1
            if number == 0:
                break
        for j in range(k - 1, -1, -1):
            out[pos] = digits[j]
            pos += 1
        if newline_crlf:
            out[pos] = 13
            pos += 1
        out[pos] = 10
        pos += 1
        for r in range(rows):
            for c in range(cols):
                if c > 0:
                    out[pos] = 44
                    pos += 1
                if not valid[r, c]:
                    out[pos] = 66  # 'B'
                    pos += 1
                    continue
                v = counts[f, r, c]
                k = 0
                while True:
                    digits[k] = 48 + v % 10
                    v //= 10
                    k += 1
                    if v == 0 and k > decimals:
                        break
                for j in range(k - 1, -1, -1):
                    if j == decimals - 1:
                        out[pos] = 46  # '.'
                        pos += 1
                    out[pos] = digits[j]
                    pos += 1
            if newline_crlf:
                out[pos] = 13
                pos += 1
            out[pos] = 10
            pos += 1
        if newline_crlf:
            out[pos] = 13
            pos += 1
        out[pos] = 10
        pos += 1
    return pos


def write_tekscan_ascii(
    path: str | os.PathLike,
    recording: InsoleRecording,
    *,
    units: str = "KPa",
    decimals: int = 1,
    start_frame: int | None = None,
    extra_header: Mapping[str, str] | None = None,
    crlf: bool = True,
) -> None:
    """Write ``recording`` as a Tekscan ASCII export (module docstring), completely or not at all.

    Values are converted from N per sensel to ``units`` at the boundary
    (pressure units divide by the sensel area) and rounded to ``decimals``
    decimals; a raw recording must be written with ``units="Raw"``. The file
    is written to a temporary file in the same folder and renamed over
    ``path`` (``os.replace``), so a failure leaves no partial file.

    Args:
        path: File to write.
        recording: The frames. Not modified.
        units: UNITS to write: a key of :data:`PRESSURE_UNITS` or
            :data:`FORCE_UNITS` (any case), or ``"Raw"``.
        decimals: Decimals of each value (0..6).
        start_frame: START_FRAME; default the recording's first frame number.
        extra_header: More ``KEY value`` lines (e.g. ``{"SENSOR_TYPE": "3000"}``).
        crlf: End lines with CRLF, as Tekscan's Windows software does.
    """
    path = Path(path)
    key = units.lower()
    if recording.unit == "raw":
        if key not in RAW_UNITS:
            raise ValueError(f"a raw recording is written with units='Raw', not {units!r}")
        factor = 1.0
    elif key in PRESSURE_UNITS:
        factor = 1.0 / (PRESSURE_UNITS[key] * recording.sensel_area)  # N per sensel -> unit
    elif key in FORCE_UNITS:
        factor = 1.0 / FORCE_UNITS[key]
    else:
        raise ValueError(f"units {units!r} not known (PRESSURE_UNITS, FORCE_UNITS or 'Raw')")
    if not 0 <= decimals <= 6:
        raise ValueError(f"decimals must be 0..6, got {decimals}")
    rows, cols = recording.shape
    first = int(recording.frame_numbers[0]) if start_frame is None else int(start_frame)
    numbers = first + np.arange(recording.frame_count, dtype=np.int64)
    counts = np.rint(recording.values * factor * 10.0**decimals).astype(np.int64)
    nl = "\r\n" if crlf else "\n"
    header = {
        "DATA_TYPE": "MOVIE",
        "SENSOR_TYPE": "3000",
        "ROWS": str(rows),
        "COLS": str(cols),
        "ROW_SPACING": f"{recording.row_spacing * 100:.6g} cm",
        "COL_SPACING": f"{recording.col_spacing * 100:.6g} cm",
        "SENSEL_AREA": f"{recording.sensel_area * 1e4:.6g} cm2",
        "SECONDS_PER_FRAME": f"{recording.seconds_per_frame:.9g}",
        "UNITS": units,
        "START_FRAME": str(first),
        "END_FRAME": str(first + recording.frame_count - 1),
    }
    clash = sorted(set(extra_header or {}) & set(header))
    if clash:
        raise ValueError(f"extra_header may not replace the keys the recording defines: {', '.join(clash)}")
    header.update(extra_header or {})
    text = "".join(f"{k} {v}{nl}" for k, v in header.items()) + f"ASCII_DATA @@{nl}{nl}"
    width = max(len(str(int(counts.max(initial=0)))), decimals + 1) + 2  # digits, '.', ','
    size = recording.frame_count * (rows * (cols * width + 2) + 30)
    out = np.empty(size, dtype=np.uint8)
    length = _format_frames(counts, recording.valid, numbers, decimals, out, crlf)
    _atomic_write(path, [text.encode("ascii"), out[:length].tobytes()])


# ---------------------------------------------------------------------------
# Calibration (section 3.4.3)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class InsoleCalibration:
    """Linear calibration of an insole's summed reading, ``force = gain * sum + offset``.

    Attributes:
        gain: N per unit of the summed reading (N per count for raw data).
        offset: N.
        correlation: Pearson r between the summed reading and the reference.
        residual_rms: RMS of reference - calibrated sum, N.
        samples: Samples used.
    """

    gain: float
    offset: float
    correlation: float
    residual_rms: float
    samples: int

    @property
    def insole_scale(self) -> float:
        """The insole's own sensitivity, reading per N: ``1 / gain``."""
        return 1.0 / self.gain

    @property
    def insole_offset(self) -> float:
        """The insole's own zero offset, in reading units: ``-offset / gain``."""
        return -self.offset / self.gain


def calibrate_insole(summed_reading: np.ndarray, reference_force: np.ndarray) -> InsoleCalibration:
    """Best-fit line from an insole's summed reading to a reference normal force (thesis 3.4.3).

    Left insole: the reference is the load cell's normal force (model-frame
    z, :func:`data_io.instruments.load_cell.to_model_frame`). Right insole: the normal
    component of eq. (3.33), :func:`data_io.analysis.subject_mass.right_foot_force`.
    Least squares of the reference on the reading, so a reading that is
    ``a * F + b`` gives ``gain = 1 / a``, ``offset = -b / a``. Both series
    must be on one clock and of equal length (one trial; the thesis fits each
    trial separately, see :func:`calibrate_trials`).

    Raises:
        DataFormatError: lengths differ, NaN/inf, fewer than 3 samples, or a
            reading that does not vary (no line can be fitted).
    """
    x = np.asarray(summed_reading, dtype=float)
    y = np.asarray(reference_force, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise DataFormatError(f"summed reading {x.shape} and reference {y.shape} differ",
                              field="reference_force", expected="two (N,) arrays on one clock")
    for name, array in (("summed_reading", x), ("reference_force", y)):
        bad = np.flatnonzero(~np.isfinite(array))
        if bad.size:
            raise DataFormatError(f"{name} holds NaN or infinity", frame=int(bad[0]), field=name,
                                  expected="finite values")
    if x.size < 3:
        raise DataFormatError(f"{x.size} samples", field="summed_reading", expected="at least 3")
    dx = x - x.mean()
    sxx = float(dx @ dx)
    if sxx <= (1e-12 * max(1.0, float(np.abs(x).max()))) ** 2 * x.size:
        raise DataFormatError("the summed insole reading does not vary: no calibration line",
                              field="summed_reading", expected="a reading that follows the load")
    dy = y - y.mean()
    gain = float(dx @ dy) / sxx
    offset = float(y.mean() - gain * x.mean())
    residual = y - (gain * x + offset)
    syy = float(dy @ dy)
    r = float(dx @ dy) / np.sqrt(sxx * syy) if syy > 0 else 0.0
    return InsoleCalibration(gain, offset, r, float(np.sqrt(np.mean(residual**2))), int(x.size))


def calibrate_trials(
    trials: Sequence[tuple[np.ndarray, np.ndarray]],
) -> list[InsoleCalibration]:
    """:func:`calibrate_insole` for each ``(summed_reading, reference_force)`` trial."""
    return [calibrate_insole(reading, reference) for reading, reference in trials]


def apply_calibration(recording: InsoleRecording, calibration: InsoleCalibration) -> np.ndarray:
    """(frames,) calibrated normal force of the foot, N: ``gain * total + offset``.

    The offset belongs to the sum, not to single sensels, so sensel values
    are not rescaled; force centres (:func:`force_centre`) depend only on
    the sensels' relative values and need no calibration.
    """
    return calibration.gain * recording.total() + calibration.offset


# ---------------------------------------------------------------------------
# Masks, hull and outline (section 3.4.4)
# ---------------------------------------------------------------------------


def insole_mask(recordings: Sequence[InsoleRecording] | InsoleRecording, *, threshold: float = 0.0) -> np.ndarray:
    """Sensels that read above ``threshold`` in any frame of any trial: the binary OR (thesis 3.4.4).

    Args:
        recordings: One foot's recordings of one subject (all trials).
        threshold: Reading above which a sensel counts as active (N, or counts).

    Returns:
        (rows, cols) bool.
    """
    if isinstance(recordings, InsoleRecording):
        recordings = [recordings]
    if not recordings:
        raise ValueError("no recordings")
    shape = recordings[0].shape
    mask = np.zeros(shape, dtype=bool)
    for k, recording in enumerate(recordings):
        if recording.shape != shape:
            raise DataFormatError(f"recording {k} is {recording.shape}, the first {shape}",
                                  file=recording.source, field="ROWS",
                                  expected="one insole grid for all of a foot's trials")
        mask |= (recording.values > threshold).any(axis=0)
    return mask


def _grid_points(shape: tuple[int, int]) -> np.ndarray:
    rows, cols = np.indices(shape)
    return np.column_stack([rows.ravel(), cols.ravel()]).astype(float)


def fill_convex_hull(mask: np.ndarray) -> np.ndarray:
    """The mask with every sensel whose centre lies in the active sensels' convex hull set (thesis 3.4.4).

    The hull is scipy's (Qhull, :class:`scipy.spatial.ConvexHull`) of the
    active sensel centres in (row, column) index space; a sensel is inside
    when its centre satisfies every hull facet inequality to 1e-9 sensel,
    so sensels on the hull's edges count. One or two active sensels, or
    collinear ones, fill the segment between the extremes. Replaces the
    thesis' three-pass scan with the same result: the filled footprint of
    Figure 3.30.
    """
    mask = np.asarray(mask, dtype=bool)
    points = np.argwhere(mask).astype(float)
    if points.shape[0] == 0:
        return mask.copy()
    grid = _grid_points(mask.shape)
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        # degenerate: all active sensels on one line (or one sensel)
        centre = points.mean(axis=0)
        _, _, vt = np.linalg.svd(points - centre)
        direction = vt[0]
        t = (points - centre) @ direction
        rel = grid - centre
        along = rel @ direction
        across = np.linalg.norm(rel - np.outer(along, direction), axis=1)
        inside = (across < 1e-9) & (along >= t.min() - 1e-9) & (along <= t.max() + 1e-9)
        return inside.reshape(mask.shape) | mask
    inside = (grid @ hull.equations[:, :2].T + hull.equations[:, 2]) <= 1e-9
    return inside.all(axis=1).reshape(mask.shape) | mask


def summed_pressure_map(recordings: Sequence[InsoleRecording] | InsoleRecording) -> np.ndarray:
    """(rows, cols) sum of every frame of every trial: the contour data of Figure 3.33 (N s / s, or counts)."""
    if isinstance(recordings, InsoleRecording):
        recordings = [recordings]
    return sum(recording.values.sum(axis=0) for recording in recordings)


@dataclass(frozen=True)
class AnkleLocation:
    """Ankle position within the insole grid, in fractional (row, column) sensel indices (thesis 3.4.5)."""

    row: float
    col: float


def estimate_ankle_location(
    filled_mask: np.ndarray,
    *,
    from_heel_fraction: float = ANKLE_FROM_HEEL_FRACTION,
) -> AnkleLocation:
    """Ankle within the footprint: ``from_heel_fraction`` of its length in front of the heel, mid-width there.

    The thesis located ankles manually on Figure 3.33's contour plots,
    "just in front of the heel" (section 3.4.5); this is the automatic
    stand-in (see :data:`ANKLE_FROM_HEEL_FRACTION`). The footprint's length
    runs from its first to its last active row (sensel edges); the column is
    the middle of the active sensels of the row at that level.
    """
    mask = np.asarray(filled_mask, dtype=bool)
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        raise DataFormatError("empty insole mask: no ankle location", field="mask",
                              expected="at least one active sensel")
    toe_edge, heel_edge = rows[0] - 0.5, rows[-1] + 0.5
    row = heel_edge - from_heel_fraction * (heel_edge - toe_edge)
    nearest = int(rows[np.argmin(np.abs(rows - row))])  # the closest row with active sensels
    cols = np.flatnonzero(mask[nearest])
    return AnkleLocation(row=float(row), col=float(0.5 * (cols[0] + cols[-1])))


def sensel_centres(
    shape: tuple[int, int], ankle: AnkleLocation, row_spacing: float, col_spacing: float
) -> np.ndarray:
    """(rows, cols, 2) centre of each sensel in the foot frame F (x_F to the toe, y_F left), m."""
    rows, cols = np.indices(shape, dtype=float)
    return np.stack([(ankle.row - rows) * row_spacing, (ankle.col - cols) * col_spacing], axis=-1)


@dataclass(frozen=True)
class InsoleOutline:
    """Outline of one insole in the foot frame F, m (thesis 3.4.4, Figure 3.31).

    Attributes:
        polygon: (P, 2) convex outline, counter-clockwise seen from above,
            on the outer sensel edges of the filled mask within the limits.
        lateral: (Q, 2) the part of ``polygon`` from the toe end round the
            outside of the foot to the heel end, starting and ending at the
            medial corners of the toe and heel edges: the piece the base of
            support uses (the inside edge is not needed, section 3.4.4).
        side: ``"left"`` or ``"right"``.
    """

    polygon: np.ndarray
    lateral: np.ndarray
    side: str


def insole_outline(
    filled_mask: np.ndarray,
    ankle: AnkleLocation,
    row_spacing: float,
    col_spacing: float,
    *,
    side: str,
    row_limits: tuple[int, int] | None = None,
    col_limits: tuple[int, int] | None = None,
) -> InsoleOutline:
    """Outline of the filled mask within sensel limits, in the foot frame (thesis 3.4.4-3.5).

    Args:
        filled_mask: (rows, cols) bool, from :func:`fill_convex_hull`.
        ankle: The ankle's grid location (:func:`estimate_ankle_location`).
        row_spacing, col_spacing: m.
        side: ``"left"`` or ``"right"`` foot (which side is lateral).
        row_limits, col_limits: Inclusive (first, last) sensel indices to
            keep, the thesis' manually chosen limits that drop outlier
            sensels; default the whole grid.

    Returns:
        An :class:`InsoleOutline`; its polygon runs along the outer edges
        (not centres) of the sensels, so it encloses their area.
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    mask = np.asarray(filled_mask, dtype=bool).copy()
    rows, cols = mask.shape
    r0, r1 = row_limits if row_limits is not None else (0, rows - 1)
    c0, c1 = col_limits if col_limits is not None else (0, cols - 1)
    limited = np.zeros_like(mask)
    limited[r0:r1 + 1, c0:c1 + 1] = mask[r0:r1 + 1, c0:c1 + 1]
    active = np.argwhere(limited).astype(float)
    if active.shape[0] == 0:
        raise DataFormatError("no active sensel within the limits: no outline", field="mask",
                              expected="an active sensel within row_limits and col_limits")
    corners = (active[:, None, :] + np.array([[-0.5, -0.5], [-0.5, 0.5], [0.5, -0.5], [0.5, 0.5]])).reshape(-1, 2)
    foot = np.column_stack([(ankle.row - corners[:, 0]) * row_spacing, (ankle.col - corners[:, 1]) * col_spacing])
    hull = ConvexHull(foot)
    polygon = foot[hull.vertices]  # counter-clockwise (scipy, 2-D)
    x, y = polygon[:, 0], polygon[:, 1]
    tol = 1e-9
    toe = np.flatnonzero(x >= x.max() - tol)
    heel = np.flatnonzero(x <= x.min() + tol)
    # medial side: -y for the left foot, +y for the right foot
    medial = (lambda idx: idx[np.argmin(y[idx])]) if side == "left" else (lambda idx: idx[np.argmax(y[idx])])
    start, stop = int(medial(toe)), int(medial(heel))
    n = len(polygon)
    # counter-clockwise from the toe goes round +y (left) first: the left foot's lateral side
    step = 1 if side == "left" else -1
    chain = [start]
    k = start
    while k != stop:
        k = (k + step) % n
        chain.append(k)
    return InsoleOutline(polygon=polygon, lateral=polygon[chain], side=side)


# ---------------------------------------------------------------------------
# Force centre (section 3.4.6)
# ---------------------------------------------------------------------------


def suppress_stuck_sensels(values: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Thesis 3.4.6 smoothing against sensels that always read very large values.

    In each frame, the largest value of each row (longitudinal position) is
    replaced by the mean of its four neighbours (up, down, left, right;
    fewer at edges and corners; blank sensels excluded); then the same is
    done for the largest value of each column (lateral position), on the
    result of the first pass. A maximum is replaced only where it is stuck
    high, i.e. above its neighbours' mean: a row or column that is all zero
    (nothing measured) or whose maximum is below its neighbours' mean is
    left as it is, so the smoothing lowers values and never adds force.

    Args:
        values: (frames, rows, cols) or (rows, cols). Not modified.
        valid: (rows, cols) bool, False for blank sensels; default all valid.

    Returns:
        A new array of the shape of ``values``.
    """
    x = np.array(values, dtype=float, copy=True)
    single = x.ndim == 2
    if single:
        x = x[None]
    frames, rows, cols = x.shape
    valid = np.ones((rows, cols), dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    weight = np.pad(valid.astype(float), 1)

    def neighbour_mean(a):
        padded = np.pad(a * valid, ((0, 0), (1, 1), (1, 1)))
        total = padded[:, :-2, 1:-1] + padded[:, 2:, 1:-1] + padded[:, 1:-1, :-2] + padded[:, 1:-1, 2:]
        count = weight[:-2, 1:-1] + weight[2:, 1:-1] + weight[1:-1, :-2] + weight[1:-1, 2:]
        return np.divide(total, count, out=np.zeros_like(total), where=count > 0)

    f = np.arange(frames)[:, None]
    # pass 1: largest of each row
    mean = neighbour_mean(x)
    r = np.arange(rows)[None, :]
    c = np.argmax(np.where(valid, x, -np.inf), axis=2)
    peak = x[f, r, c]
    x[f, r, c] = np.where(valid[r, c] & (peak > 0) & (peak > mean[f, r, c]), mean[f, r, c], peak)
    # pass 2: largest of each column
    mean = neighbour_mean(x)
    c = np.arange(cols)[None, :]
    r = np.argmax(np.where(valid, x, -np.inf), axis=1)
    peak = x[f, r, c]
    x[f, r, c] = np.where(valid[r, c] & (peak > 0) & (peak > mean[f, r, c]), mean[f, r, c], peak)
    return x[0] if single else x


@dataclass(frozen=True)
class ForceCentre:
    """Per-frame centre of force of one insole (thesis 3.4.6).

    Attributes:
        total: (frames,) summed sensel values (N, or counts before calibration).
        position: (frames, 2) centre of force in the frame of the ``centres``
            passed (foot frame F: x to the toe, y left), m. NaN where not
            ``loaded``; check the flag.
        loaded: (frames,) bool, total above ``min_total``.
    """

    total: np.ndarray
    position: np.ndarray
    loaded: np.ndarray


def force_centre(
    values: np.ndarray,
    centres: np.ndarray,
    *,
    min_total: float = 0.0,
) -> ForceCentre:
    """Value-weighted mean sensel centre of each frame: the foot's centre of force (thesis 3.4.6).

    Args:
        values: (frames, rows, cols) sensel values, >= 0 (optionally after
            :func:`suppress_stuck_sensels`). Not modified.
        centres: (rows, cols, 2) sensel centres, m (:func:`sensel_centres`).
        min_total: Frames whose sum is not above this are flagged unloaded
            (``loaded`` False, position NaN): an unloaded foot has no centre.
    """
    values = np.asarray(values, dtype=float)
    centres = np.asarray(centres, dtype=float)
    if values.ndim != 3 or centres.shape != values.shape[1:] + (2,):
        raise ValueError(f"values {values.shape} and centres {centres.shape} do not match")
    total = values.sum(axis=(1, 2))
    moment = np.einsum("frc,rck->fk", values, centres)
    loaded = total > min_total
    position = np.full((values.shape[0], 2), np.nan)
    position[loaded] = moment[loaded] / total[loaded, None]
    return ForceCentre(total=total, position=position, loaded=loaded)


# ---------------------------------------------------------------------------
# Synthetic recordings
# ---------------------------------------------------------------------------


def synthetic_footprint(
    shape: tuple[int, int] = (F_SCAN_ROWS, F_SCAN_COLS),
    *,
    spacing: float = F_SCAN_SPACING,
    foot_length: float = 0.26,
    foot_width: float = 0.095,
    arch_gap: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """A plausible adult footprint on an insole grid: (insole, footprint) bool masks (rows, cols).

    ``insole`` is the trimmed insole (False sensels are written as ``B``):
    a rounded outline ``foot_length`` x ``foot_width`` (m) starting two rows
    from the top. ``footprint`` is the part that touches the shoe: heel and
    forefoot pads joined along the lateral side, with a medial arch gap and
    a few toe gaps, so that the convex-hull fill (Figure 3.30) has holes to
    fill. The grid is symmetric in the columns, so it serves either foot.
    """
    rows, cols = shape
    r, c = np.indices(shape, dtype=float)
    x = (r - 2.0) * spacing  # from the toe end, m
    y = (c - (cols - 1) / 2.0) * spacing  # across, m
    u = x / foot_length  # 0 at the toe, 1 at the heel
    half = 0.5 * foot_width * np.where(u < 0.75, 1.0 - 0.5 * (u - 0.35) ** 2, 0.85 - 1.8 * (u - 0.75) ** 2)
    half = np.where(u < 0.1, half * np.sqrt(np.clip(u / 0.1, 0, 1)), half)
    insole = (u >= 0) & (u <= 1) & (np.abs(y) <= half)
    footprint = insole & (np.abs(y) <= half - 0.5 * spacing)
    if arch_gap:
        arch = (u > 0.4) & (u < 0.7) & (y < 0.0)
        toes = (u < 0.1) & (np.abs(np.sin(np.pi * (c - 1) / 4.0)) < 0.3)
        footprint &= ~arch & ~toes
    return insole, footprint


def synthetic_insole_recording(
    normal_force: np.ndarray,
    centre_of_force: np.ndarray,
    footprint: np.ndarray,
    ankle: AnkleLocation,
    *,
    insole: np.ndarray | None = None,
    spacing: float = F_SCAN_SPACING,
    seconds_per_frame: float = 0.01,
    scale: float = 1.0,
    offset: float = 0.0,
    raw: bool = False,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    start_frame: int = 1,
) -> InsoleRecording:
    """Frames whose sum is ``scale * normal_force + offset`` and whose centre of force is ``centre_of_force``.

    The pressure over ``footprint`` is a smooth base pattern (heel and
    forefoot pads) times an exponential tilt ``exp(a . p)`` whose ``a`` is
    solved (Newton) so that the value-weighted centre is the requested one,
    to about 1e-6 m for centres inside the footprint (before ``offset``
    and ``noise``, which move it). ``offset``
    is spread evenly over the footprint; ``noise`` (reading units) is
    Gaussian per sensel and clipped at zero.

    Args:
        normal_force: (frames,) N, the foot's normal force (>= 0).
        centre_of_force: (frames, 2) m, in the foot frame F.
        footprint: (rows, cols) bool, loaded sensels.
        ankle: Ankle grid location (defines the foot frame).
        insole: (rows, cols) bool, the trimmed insole (others blank); default all valid.
        spacing: m, sensel pitch.
        seconds_per_frame: s.
        scale, offset: The insole's miscalibration: reading = scale * force + offset.
        raw: Store as raw counts (``unit="raw"``) rather than N.
        noise: Per-sensel noise standard deviation, reading units.
        rng: Random generator for the noise.
        start_frame: First Tekscan frame number.
    """
    force = np.asarray(normal_force, dtype=float)
    target = np.asarray(centre_of_force, dtype=float)
    footprint = np.asarray(footprint, dtype=bool)
    if target.shape != force.shape + (2,):
        raise ValueError(f"centre_of_force {target.shape} does not match normal_force {force.shape}")
    centres = sensel_centres(footprint.shape, ankle, spacing, spacing)
    x = centres[..., 0]
    span = x[footprint].max() - x[footprint].min()
    heel_x, fore_x = x[footprint].min() + 0.12 * span, x[footprint].min() + 0.72 * span
    base = (np.exp(-0.5 * ((x - heel_x) / (0.12 * span)) ** 2)
            + 0.8 * np.exp(-0.5 * ((x - fore_x) / (0.15 * span)) ** 2) + 0.15) * footprint
    p = centres[footprint]  # (S, 2)
    w0 = base[footprint] / base[footprint].sum()
    p0 = p - w0 @ p
    # exponential tilt w ~ w0 exp(a . p): positive, and its mean moves monotonically with a;
    # Newton on a (the Jacobian of the mean is the tilted covariance)
    tilt = np.zeros(target.shape)
    goal = target - w0 @ p
    products = np.column_stack([p0[:, 0] ** 2, p0[:, 0] * p0[:, 1], p0[:, 1] ** 2])  # (S, 3)
    for _ in range(_TILT_ITERATIONS):
        exponent = tilt @ p0.T
        weights = w0 * np.exp(exponent - exponent.max(axis=1, keepdims=True))
        weights /= weights.sum(axis=1, keepdims=True)
        mean = weights @ p0
        second = weights @ products
        covariance = np.empty(target.shape + (2,))
        covariance[:, 0, 0] = second[:, 0] - mean[:, 0] ** 2
        covariance[:, 0, 1] = covariance[:, 1, 0] = second[:, 1] - mean[:, 0] * mean[:, 1]
        covariance[:, 1, 1] = second[:, 2] - mean[:, 1] ** 2
        tilt = tilt + np.linalg.solve(covariance, (goal - mean)[..., None])[..., 0]
    exponent = tilt @ p0.T
    weights = w0 * np.exp(exponent - exponent.max(axis=1, keepdims=True))
    weights /= weights.sum(axis=1, keepdims=True)
    values = np.zeros(force.shape + footprint.shape)
    reading = scale * force[:, None] * weights + offset / footprint.sum()
    values[:, footprint] = reading
    if noise > 0:
        rng = np.random.default_rng() if rng is None else rng
        values[:, footprint] += noise * rng.standard_normal((force.size, int(footprint.sum())))
    values = np.clip(values, 0.0, None)
    valid = np.ones(footprint.shape, dtype=bool) if insole is None else np.asarray(insole, dtype=bool)
    return InsoleRecording(values=values, valid=valid,
                           frame_numbers=start_frame + np.arange(force.size),
                           seconds_per_frame=seconds_per_frame, row_spacing=spacing,
                           col_spacing=spacing, sensel_area=spacing * spacing,
                           unit="raw" if raw else "N")


# ---------------------------------------------------------------------------
# Plot (Figure 3.30)
# ---------------------------------------------------------------------------


def plot_mask_hull(mask: np.ndarray, filled: np.ndarray, *, axes=None):
    """Figure 3.30: the insole mask before and after the convex-hull fill, side by side.

    Returns the two matplotlib axes (made in a new figure unless ``axes``,
    a pair of axes, is given). Images are drawn toe up, as the thesis plots.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(5, 6), sharey=True)
    for ax, image, title in zip(axes, (mask, filled), ("mask", "convex hull")):
        ax.imshow(np.asarray(image, dtype=float), cmap="Greys", vmin=0, vmax=1, origin="upper",
                  interpolation="nearest")
        ax.set_title(title)
        ax.set_xlabel("column")
    axes[0].set_ylabel("row (toe at the top)")
    return axes
