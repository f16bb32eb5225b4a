"""A synthetic study on disk: its layout, one trial's files, the NAV logs, and reading it back.

A study (written by ``diagrams.studies.synthetic.study.write_study``, the
``shipbalance synth`` command, which simulates the model) is laid out as::

    README.md                  what the study is, its recipe, every file's format
    platform.json              the experimenters' survey: positions relative to the AHRS (processing may read it)
    trials.csv                 the protocol sheet: subject, trial, direction_deg, folder
    subject01/nav/NAV_*.txt    the NAV unit's NMEA logs over the session
    subject01/trial01/         ahrs.csv head_imu.csv load_cell.csv left_insole.asf right_insole.asf motion_capture.bvh
    truth/                     recipe.json, subject01.json, subject01_trial01.json (+ .npz): processing never reads it

This module holds what needs no model: :func:`write_trial` writes one
trial's recordings with the instruments' own writers (:mod:`data_io.instruments`),
each to the resolution of its instrument, and its truth; :func:`write_nav_logs`
a session's NAV logs; :func:`compress_file` stores a file compressed
(``ahrs.csv.xz``); :func:`read_study` reads a study's index back and
:func:`expand_study` writes a plain copy of a compressed study for the readers.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import lzma
import os
import shutil
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path

import numpy as np

from data_io._files import read_file_bytes, read_json_object, read_text
from data_io.checks import DECK_POINT_LIMIT, parse_decimal
from data_io.errors import DataFormatError, ParameterError
from data_io.folders import write_folder
from data_io.instruments.ahrs_csv import write_ahrs_csv
from data_io.instruments.bvh import IPI_LENGTH_UNIT, write_bvh
from data_io.instruments.head_imu import write_head_imu_csv
from data_io.instruments.load_cell import write_load_cell_csv
from data_io.instruments.seapath import write_seapath_log
from data_io.instruments.tekscan import write_tekscan_ascii
from data_io.kinematics import bryant_rotation
from data_io.synthetic.instruments import nav_reading
from data_io.synthetic.motion_capture import MotionCaptureModel
from data_io.synthetic.recipe import SessionPlan, stream_rng, trial_name

__all__ = [
    "COMPRESSIONS",
    "FILES",
    "StudyIndex",
    "StudyTrial",
    "TrialData",
    "compress_file",
    "expand_study",
    "jsonable",
    "read_study",
    "write_nav_logs",
    "write_trial",
]

#: RMS multiples beyond which a NAV time stamp's jitter is clipped (the logger's clock is bounded)
STAMP_JITTER_BOUND = 2.5

#: The recordings of one trial: stream -> file name.
FILES = {"ahrs": "ahrs.csv", "head_imu": "head_imu.csv", "load_cell": "load_cell.csv",
         "left_insole": "left_insole.asf", "right_insole": "right_insole.asf", "motion_capture": "motion_capture.bvh"}
COMPRESSIONS = ("none", "gz", "xz")
_SUFFIX = {"none": "", "gz": ".gz", "xz": ".xz"}
# xz: LZMA2 at preset 6 with matches followed to 273 bytes (the insoles' frames repeat most of the last one's
# lines: a third smaller than preset 6 alone, at twice its time); the truth's NPZ (float32 columns) through the
# delta filter first, byte by byte from the same byte of the previous value
_XZ_TEXT = [{"id": lzma.FILTER_LZMA2, "preset": 6, "nice_len": 273, "depth": 24}]
_XZ_ARRAYS = [{"id": lzma.FILTER_DELTA, "dist": 4}, {"id": lzma.FILTER_LZMA2, "preset": 9 | lzma.PRESET_EXTREME}]


def compress_file(path: Path, kind: str) -> Path:
    """Replace ``path`` by its compressed copy (``kind`` one of :data:`COMPRESSIONS`); returns the new path.

    Every xz file is standard (``xz -d`` and :func:`expand_study` read it).
    """
    if kind not in COMPRESSIONS:
        raise ParameterError(f"compression must be one of {COMPRESSIONS}, got {kind!r}", name="kind")
    if kind == "none":
        return path
    data = path.read_bytes()
    target = path.with_name(path.name + _SUFFIX[kind])
    if kind == "xz":
        packed = lzma.compress(data, format=lzma.FORMAT_XZ,
                               filters=_XZ_ARRAYS if path.suffix == ".npz" else _XZ_TEXT)
    else:
        packed = gzip.compress(data, compresslevel=9, mtime=0)
    target.write_bytes(packed)
    path.unlink()
    return target


@dataclass(frozen=True)
class TrialData:
    """One trial's recordings (SI objects of :mod:`data_io.instruments`) and its truth."""

    recordings: dict
    truth: dict  # JSON-able scalars and small arrays
    series: dict  # name -> array, the truth's time series (true clock)


def write_trial(data: TrialData, folder: Path, truth_folder: Path, name: str, *,
                bvh_decimals: int = MotionCaptureModel.decimals) -> dict[str, Path]:
    """Write a trial's recordings into ``folder`` and its truth as ``truth_folder/<name>.json`` and ``.npz``.

    Each recording carries the digits its instrument resolves, no more: the
    AHRS400's 16-bit words (0.0055 deg, 0.009 deg/s, 0.09 mg) as 0.01 deg,
    0.01 deg/s and 0.1 mg; the Xsens as 0.01 m/s^2 and 0.001 rad/s (a third
    and a fifth of its noise, 0.02-0.03 m/s^2 and 0.005 rad/s RMS at 100 Hz);
    the ATI's counts, averaged from 1000 Hz to 100 Hz, as 0.01 N and 0.001 N m;
    Tekscan's whole raw counts; iPi's skeleton as 0.01 cm and 0.01 deg (the Kinects resolve
    millimetres; ``bvh_decimals``, the recipe's ``MotionCaptureModel.decimals``).
    The truth's arrays are stored column by column (Fortran order: each series contiguous).
    """
    folder.mkdir(parents=True, exist_ok=True)
    truth_folder.mkdir(parents=True, exist_ok=True)
    r = data.recordings
    paths = {stream: folder / file for stream, file in FILES.items()}
    write_ahrs_csv(paths["ahrs"], r["ahrs"], metadata={"sensor": "Crossbow AHRS400", "sample_rate_hz": "100"},
                   angle_decimals=2, rate_decimals=2, acceleration_decimals=4)
    write_head_imu_csv(paths["head_imu"], r["head_imu"], metadata={"sensor": "Xsens (helmet)"},
                       acceleration_decimals=2, rate_decimals=3)
    write_load_cell_csv(paths["load_cell"], r["load_cell"], float_format=["%.3f"] + ["%.2f"] * 3 + ["%.3f"] * 3)
    for side in ("left", "right"):
        write_tekscan_ascii(paths[f"{side}_insole"], r[f"{side}_insole"], units="Raw", decimals=0,
                            extra_header={"SENSOR_ID": f"{side.upper()}-FSCAN-3000"})
    write_bvh(paths["motion_capture"], r["motion_capture"], length_unit=IPI_LENGTH_UNIT,
              decimals=bvh_decimals, delimiter="\t")
    (truth_folder / f"{name}.json").write_text(json.dumps(data.truth, indent=1) + "\n", encoding="utf-8")
    paths["truth"] = truth_folder / f"{name}.npz"
    np.savez(paths["truth"], **{k: np.asfortranarray(v) for k, v in data.series.items()})
    return paths


def write_nav_logs(plan: SessionPlan, folder: Path) -> list[Path]:
    """The session's NAV logs: files of ``NavModel.file_duration`` s of its clock (thesis section 3.2.2).

    The NAV samples uniformly on its own clock (UTC + ``nav_offset``) at its
    rate, logging from ``NavModel.logged_margin`` s before the session's
    span (:attr:`~data_io.synthetic.recipe.SessionPlan.span`) to as long
    after it; the log is split at the whole ``file_duration`` windows of its
    day, each file named by its window's start on the NAV's clock.
    """
    model = plan.recipe.instruments.nav
    rng = stream_rng(plan.recipe.seed, plan.subject_index, 0, "nav")
    start, end = plan.span
    # own clock: seconds of day + nav_offset, sampled uniformly
    first = np.floor((plan.seconds_of_day + start - model.logged_margin + plan.nav_offset) * model.sample_rate)
    last = np.ceil((plan.seconds_of_day + end + model.logged_margin + plan.nav_offset) * model.sample_rate)
    own = np.arange(first, last) / model.sample_rate
    true = own - plan.seconds_of_day - plan.nav_offset
    harmonic = plan.sea.harmonics()
    dof = harmonic.dof_derivatives(true)[0]
    point = np.asarray(plan.recipe.layout.nav, dtype=float)
    height = dof[:, 5] + (bryant_rotation(dof[:, :3]) @ point)[:, 2]
    roll, pitch, heading, heave = nav_reading(dof[:, :3], height, plan.sea.ship_heading, model, rng)
    # a logger's stamp is early or late by a few milliseconds, never by a Gaussian tail's ten: bounded at
    # STAMP_JITTER_BOUND RMS (a six-minute, eight-subject study drew a 5-sigma stamp its reader refuses)
    stamps = own + model.stamp_jitter * np.clip(rng.standard_normal(own.size), -STAMP_JITTER_BOUND,
                                                STAMP_JITTER_BOUND)
    midnight = plan.epoch.replace(hour=0, minute=0, second=0, microsecond=0)
    window = np.floor(own / model.file_duration)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for w in np.unique(window):
        keep = window == w
        begin = midnight + timedelta(seconds=float(w * model.file_duration))
        path = folder / f"NAV_{begin:%Y%m%dT%H%M%S}Z.txt"
        write_seapath_log(path, midnight, stamps[keep], roll[keep], pitch[keep], heading[keep], heave[keep])
        paths.append(path)
    return paths


@dataclass(frozen=True)
class StudyTrial:
    """One row of ``trials.csv`` with its files (plain or compressed paths, as stored)."""

    subject: str
    trial: int
    direction: float  # rad, the standing direction about the deck normal from the bow (pi/2 faces port)
    folder: Path

    def path(self, stream: str) -> Path:
        """The file of ``stream`` (a key of :data:`FILES`)."""
        plain = self.folder / FILES[stream]
        if plain.exists():
            return plain
        for suffix in (".xz", ".gz"):
            packed = plain.with_name(plain.name + suffix)
            if packed.exists():
                return packed
        raise FileNotFoundError(f"{plain}: no {stream} recording")

    @property
    def truth_name(self) -> str:
        return f"{self.subject}_{trial_name(self.trial)}"


@dataclass(frozen=True)
class StudyIndex:
    """A study folder's index: its trials and the platform survey (what processing may read)."""

    folder: Path
    trials: tuple[StudyTrial, ...]
    platform: dict

    def nav_logs(self, subject: str) -> list[Path]:
        """The subject's NAV files, in time order."""
        return sorted((self.folder / subject / "nav").glob("NAV_*.txt*"))

    def truth(self, trial: StudyTrial) -> tuple[dict, dict]:
        """(JSON, arrays) of a trial's truth, for judging a processing, never for doing it."""
        base = self.folder / "truth" / trial.truth_name
        scalars = json.loads(base.with_suffix(".json").read_text(encoding="utf-8"))
        with np.load(base.with_suffix(".npz")) as arrays:
            return scalars, {k: arrays[k] for k in arrays.files}

    def subject_truth(self, subject: str) -> dict:
        return json.loads((self.folder / "truth" / f"{subject}.json").read_text(encoding="utf-8"))


#: The protocol sheet's columns (``trials.csv``); ``direction_deg`` is the standing direction in degrees.
TRIAL_COLUMNS = ("subject", "trial", "direction_deg", "folder")
#: Earlier names of protocol-sheet columns that :func:`read_study` still reads: a study written before the
#: standing direction had one name (``orientation_deg``, the same degrees) -> the column's name now.
TRIAL_COLUMN_ALIASES = {"orientation_deg": "direction_deg"}
#: The platform survey's fields (``platform.json``) processing reads, each a number or three (m, ship axes,
#: from the AHRS); ``load_cell_rotation_deg`` (deg) may be left out (135).
PLATFORM_FIELDS = {"deck_height": 1, "motion_capture_origin": 3, "nav": 3, "load_cell_rotation_deg": 1}


def _platform(path: Path) -> dict:
    """``platform.json``'s survey, every field of :data:`PLATFORM_FIELDS` a finite number (or three)."""
    expected = "a JSON object with deck_height (m), motion_capture_origin and nav (3 numbers each, m)"
    platform = read_json_object(path, expected)
    for name, size in PLATFORM_FIELDS.items():
        if name not in platform:
            if name == "load_cell_rotation_deg":
                continue
            raise DataFormatError("missing", file=path, field=name, expected=expected)
        value = platform[name]
        values = value if isinstance(value, list) and size > 1 else [value]
        what = "a number" if size == 1 else f"a list of {size} numbers"
        if len(values) != size or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                          and np.isfinite(v) and abs(v) <= DECK_POINT_LIMIT for v in values):
            raise DataFormatError(f"{value!r} is not {what}", file=path, field=name,
                                  expected=f"{what}, finite, within +-{DECK_POINT_LIMIT:g}")
    return platform


def read_study(folder: str | os.PathLike) -> StudyIndex:
    """The index of a study folder written by :func:`write_study` (plain or compressed).

    Raises:
        DataFormatError: ``trials.csv`` or ``platform.json`` does not read (not UTF-8, a column or field
            missing, a trial number that is not a whole number, a standing direction that is not a finite
            number of degrees, a survey value that is not a finite number), naming the file, line and field.

    The standing direction is read from ``direction_deg`` (degrees) and kept in radians
    (:attr:`StudyTrial.direction`); a sheet with the earlier column name ``orientation_deg`` reads the same
    (:data:`TRIAL_COLUMN_ALIASES`).
    """
    folder = Path(folder)
    index = folder / "trials.csv"
    expected = "a CSV of columns " + ", ".join(TRIAL_COLUMNS)
    reader = csv.DictReader(io.StringIO(read_text(index, expected), newline=""))
    trials = []
    try:
        names, spelled = list(reader.fieldnames or ()), {}
        for old, new in TRIAL_COLUMN_ALIASES.items():  # an index written with an earlier column name
            if old in names and new not in names:
                names[names.index(old)], spelled[new] = new, old
        reader.fieldnames = names
        missing = [c for c in TRIAL_COLUMNS if c not in names]
        if missing:
            raise DataFormatError("no such column", file=index, line=1, field=missing[0], expected=expected)
        for row in reader:
            where = {"file": index, "line": reader.line_num}
            if any(row.get(c) is None for c in TRIAL_COLUMNS):
                raise DataFormatError("too few fields", **where, expected=expected)
            if not row["trial"].strip().isdecimal() or not row["trial"].strip().isascii():
                raise DataFormatError(f"{row['trial']!r} is not a trial number", **where, field="trial",
                                      expected="a whole number (1, 2, ...)")
            direction_deg = parse_decimal(row["direction_deg"])
            if direction_deg is None or not abs(direction_deg) <= 360.0:
                raise DataFormatError(f"{row['direction_deg']!r} is not a standing direction", **where,
                                      field=spelled.get("direction_deg", "direction_deg"),
                                      expected="a finite number of degrees within +-360")
            if not row["folder"].strip() or not row["subject"].strip():
                name = "folder" if not row["folder"].strip() else "subject"
                raise DataFormatError("empty", **where, field=name, expected=expected)
            trials.append(StudyTrial(subject=row["subject"], trial=int(row["trial"]),
                                     direction=float(np.radians(direction_deg)),  # deg in the file -> rad
                                     folder=folder / row["folder"]))
    except csv.Error as error:
        raise DataFormatError(f"not CSV ({error})", file=index, line=reader.line_num, expected=expected) from None
    return StudyIndex(folder=folder, trials=tuple(trials), platform=_platform(folder / "platform.json"))


def expand_study(source: str | os.PathLike, target: str | os.PathLike) -> Path:
    """A plain copy of a (compressed) study in ``target``, written completely or not at all.

    ``target`` must not exist; if another process creates it first, that copy
    is kept and this one discarded (so concurrent callers agree).
    """
    source, target = Path(source), Path(target)
    if target.exists():
        return target

    def build(tree: Path) -> None:
        for path in source.rglob("*"):
            if path.is_dir():
                continue
            relative = path.relative_to(source)
            if relative.name in ("__init__.py",) or "__pycache__" in relative.parts:
                continue
            out = tree / relative
            out.parent.mkdir(parents=True, exist_ok=True)
            if path.suffix in (".xz", ".gz"):  # the readers' decompression, which names a corrupt file
                out.with_suffix("").write_bytes(read_file_bytes(path))
            else:
                shutil.copyfile(path, out)

    write_folder(target, build, mode="create", signature="shipbalance expand_study")
    return target


def jsonable(value):
    """``value`` with numpy arrays, scalars and tuples made JSON's own types (a truth file's contents)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value
